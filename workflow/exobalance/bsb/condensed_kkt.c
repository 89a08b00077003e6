/* The condensed KKT solver: a linear solver for IPOPT with the MA27 interface (IPOPT loads it
 * through its options linear_solver = ma27, hsllib = this library).
 *
 * IPOPT's KKT system has, in this order, the NLP's variables x (n_x rows), a slack s_i for each
 * inequality row, and the constraint rows; a slack has a positive diagonal and one coupling (-1)
 * to its row (the solver also takes several per row). IPOPT's restoration phase eliminates its
 * extra variables itself and passes systems of the same form. The solver
 *   1. eliminates each slack onto its row, leaving the row an effective diagonal d_r < 0;
 *   2. eliminates every inequality row with d_r < -threshold onto the variables (adding
 *      a_r a_r' / |d_r| to their block; one negative eigenvalue each);
 *   3. factors the rest (the variables, the equality rows and the nearly active rows, whose
 *      -1/d_r would swamp the Hessian; see keep_rows) by an LDL' without pivoting in an
 *      envelope: the variables in the order given by condensed_configure (the spline's control
 *      points in time order), each kept row right after the last variable it touches, so the
 *      envelope is a band.
 * The inertia is exact (Sylvester): one negative eigenvalue per eliminated row plus D's
 * negatives. A pivot that vanishes is reported as singularity, which makes IPOPT perturb.
 *
 * Every piece of state lives in the arrays IPOPT allocates for one instance and frees with it:
 * IKEEP (3N integers, kept from the symbolic factorization) holds the variables' order and the
 * threshold, copied from condensed_configure by ma27ad; IW holds the structure (analysed by the
 * first ma27bd into IW, again whenever IPOPT gives a new IW) and the integer part of each
 * factorization; A holds, beyond the matrix values, the doubles of each factorization. A
 * factorization that needs more of A or IW than IPOPT gave returns MA27's -4 or -3 with the size,
 * and IPOPT allocates more and calls again. Nothing is kept between calls outside these arrays
 * but the configuration for the next ma27ad. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

extern void dsyrk_(const char *uplo, const char *trans, const int *n, const int *k, const double *alpha,
                   const double *a, const int *lda, const double *beta, double *c, const int *ldc);

#define KEPT_BUDGET 2 /* kept rows beyond this times the variables: the iterate is far from an optimum */
#define KEPT_PER_VARIABLE 2 /* then the most rows kept per group: this times its variables */

/* IKEEP's layout: a mark that ma27ad filled it, the number of variables, the threshold (a double in
 * two integers), where and how long the IW is that holds the analysed structure (none yet: 0), the
 * order */
enum { KEEP_MARK, KEEP_NX, KEEP_THRESHOLD, KEEP_IW = KEEP_THRESHOLD + 2, KEEP_LIW = KEEP_IW + 2, KEEP_ORDER };
#define MARK 0x6b6b7431

typedef struct {
  int n, nz, nx, n_rows, n_groups, m, n_slacks, n_kept, total;
  int *next_int;                         /* the next free integer of IW while it is laid out */
  int *irn, *icn;                        /* the structure, 0-based */
  double threshold;                      /* rows with d_r above -threshold stay factorised */
  /* in IW: the structure */
  int *order, *rank;                     /* rank -> variable, variable -> rank */
  int *var_first;                        /* per rank: lowest rank in its envelope */
  int *row_of, *row_index;               /* row number -> KKT index; KKT index -> row number or -1 */
  int *slack_index, *slack_row, *slack_number; /* per slack: KKT index, row; KKT index -> slack */
  int *has_slack;                        /* per row: whether a slack is eliminated onto it */
  int *row_min, *row_max;                /* per row: lowest and highest rank it touches */
  int *by_max;                           /* rows sorted by row_max */
  int *row_start, *row_slot;             /* per row: the group slot of each of its entries */
  int *row_entry;                        /* ... and the entry's index in A */
  int *row_group, *group_start, *group_rank; /* per group: the ranks of its variables */
  int widest, tallest;                   /* the most variables and rows of a group */
  /* in IW: per factorization */
  int *row_target;                       /* per row entry: its variable's envelope position */
  int *kept, *pos_var, *pos_row, *first, *env_start;
  size_t env_size;
  /* in A beyond the matrix values, per factorization (bound by bind_doubles to the A of each call) */
  double *row_value;                     /* per row entry: its value */
  double *d, *sigma, *coupling;          /* per row: effective diagonal; per slack: diagonal, coupling */
  double *D, *group_block, *group_rows, *y, *env;
} State;

#define HEADER_INTS ((int)((sizeof(State) + sizeof(int) - 1) / sizeof(int)))

/* The integers of IW a system of N rows and NZ entries needs at most (the arrays `analyse` takes). */
static long iw_needed(long n, long nz) { return HEADER_INTS + 20 * n + 6 * nz + 32; }

/* The doubles of A beyond the matrix values a factorization needs, its envelope of env_size aside. */
static size_t doubles_before_envelope(const State *s) {
  size_t dim = (size_t)s->nx + s->n_rows;
  return (size_t)s->total + 1 + s->n_rows + 1 + 2 * ((size_t)s->n_slacks + 1) + 2 * (dim + 1)
         + (size_t)s->widest * s->widest + 1 + (size_t)s->widest * s->tallest + 1;
}

/* Points the double arrays at the part of A beyond the matrix values (`work`). */
static void bind_doubles(State *s, double *work) {
  size_t dim = (size_t)s->nx + s->n_rows;
  s->row_value = work; work += s->total + 1;
  s->d = work; work += s->n_rows + 1;
  s->sigma = work; work += s->n_slacks + 1;
  s->coupling = work; work += s->n_slacks + 1;
  s->D = work; work += dim + 1;
  s->y = work; work += dim + 1;
  s->group_block = work; work += (size_t)s->widest * s->widest + 1;
  s->group_rows = work; work += (size_t)s->widest * s->tallest + 1;
  s->env = work;
}

/* The next `count` integers of the IW the structure is laid out in. */
static int *take(State *s, long count) { int *p = s->next_int; s->next_int += count; return p; }

static void store_double(int *to, double v) { memcpy(to, &v, sizeof(v)); }
static double load_double(const int *from) { double v; memcpy(&v, from, sizeof(v)); return v; }
static void store_address(int *to, const void *p) { uintptr_t v = (uintptr_t)p; memcpy(to, &v, sizeof(v)); }
static uintptr_t load_address(const int *from) { uintptr_t v; memcpy(&v, from, sizeof(v)); return v; }

static int configured_nx = -1;
static int *configured_order = NULL;
static double configured_threshold = 1e-5;

/* The variables of the systems whose structure ma27ad is given next: their number, their
 * factorization order, the elimination threshold (each instance copies them into its IKEEP). */
int condensed_configure(int nx, const int *order, double threshold) {
  free(configured_order);
  configured_order = malloc(sizeof(int) * (nx > 0 ? nx : 1));
  char *seen = calloc(nx > 0 ? nx : 1, 1);
  for (int a = 0; a < nx; a++) {
    if (order[a] < 0 || order[a] >= nx || seen[order[a]]) { free(seen); configured_nx = -1; return -1; }
    seen[order[a]] = 1;
    configured_order[a] = order[a];
  }
  free(seen);
  configured_nx = nx;
  configured_threshold = threshold;
  return 0;
}

/* The structure: slacks, rows, the rows' variables in groups of rows with the same variables
 * (the rows of one collocation point), each variable's envelope. 0 or an error code. */
static int analyse(State *s) {
  int n = s->n, nz = s->nz, nx = s->nx;
  /* per non-variable index: its variable entries, its first other non-variable partner, whether more */
  int *partner = malloc(sizeof(int) * n), *var_links = calloc(n, sizeof(int));
  char *several = calloc(n, 1);
  for (int i = 0; i < n; i++) partner[i] = -1;
  for (int k = 0; k < nz; k++) {
    int i = s->irn[k], j = s->icn[k];
    if (i == j) continue;
    if (i >= nx && j >= nx) {
      if (partner[i] < 0) partner[i] = j; else several[i] |= partner[i] != j;
      if (partner[j] < 0) partner[j] = i; else several[j] |= partner[j] != i;
    } else if (i >= nx) var_links[i]++;
    else if (j >= nx) var_links[j]++;
  }
  /* a slack: one coupling to a row and nothing else; of two indices coupled only to each other,
     IPOPT orders the slack first (x, s, equality rows, inequality rows) */
  s->row_index = take(s, n);
  s->slack_number = take(s, n);
  s->slack_index = take(s, n);
  s->slack_row = take(s, n);
  s->n_rows = s->n_slacks = 0;
  for (int i = 0; i < n; i++) s->row_index[i] = s->slack_number[i] = -1;
  for (int i = nx; i < n; i++) {
    int j = partner[i], alone = var_links[i] == 0 && !several[i] && j >= 0;
    int partner_alone = j >= 0 && var_links[j] == 0 && !several[j];
    if (alone && (!partner_alone || i < j)) s->slack_index[s->slack_number[i] = s->n_slacks++] = i;
    else s->row_index[i] = s->n_rows++;
  }
  int bad = 0;
  s->row_of = take(s, s->n_rows + 1);
  s->has_slack = take(s, s->n_rows + 1);
  memset(s->has_slack, 0, sizeof(int) * (s->n_rows + 1));
  for (int i = nx; i < n; i++) if (s->row_index[i] >= 0) s->row_of[s->row_index[i]] = i;
  for (int k = 0; k < s->n_slacks; k++) {
    int r = s->row_index[partner[s->slack_index[k]]];
    if (r < 0) bad = 1;
    else { s->slack_row[k] = r; s->has_slack[r] = 1; }
  }
  for (int k = 0; k < nz; k++) /* rows coupled to each other: not IPOPT's form */
    bad |= s->irn[k] != s->icn[k] && s->row_index[s->irn[k]] >= 0 && s->row_index[s->icn[k]] >= 0;
  free(partner); free(var_links); free(several);
  if (bad) return -2;

  /* each row's entries, sorted by rank */
  int R = s->n_rows;
  int *count = calloc(R + 1, sizeof(int));
  for (int k = 0; k < nz; k++) {
    int i = s->irn[k], j = s->icn[k];
    if (i < nx && j >= nx && s->row_index[j] >= 0) count[s->row_index[j]]++;
    else if (j < nx && i >= nx && s->row_index[i] >= 0) count[s->row_index[i]]++;
  }
  s->row_start = take(s, R + 1);
  s->row_start[0] = 0;
  for (int r = 0; r < R; r++) s->row_start[r + 1] = s->row_start[r] + count[r];
  int total = s->row_start[R];
  long *keyed = malloc(sizeof(long) * (total > 0 ? total : 1)); /* rank * nz + entry, to sort */
  memset(count, 0, sizeof(int) * (R + 1));
  for (int k = 0; k < nz; k++) {
    int i = s->irn[k], j = s->icn[k], r = -1, v = -1;
    if (i < nx && j >= nx && s->row_index[j] >= 0) { r = s->row_index[j]; v = i; }
    else if (j < nx && i >= nx && s->row_index[i] >= 0) { r = s->row_index[i]; v = j; }
    if (r >= 0) keyed[s->row_start[r] + count[r]++] = (long)s->rank[v] * nz + k;
  }
  free(count);
  s->total = total;
  s->row_entry = take(s, total + 1);
  s->row_slot = take(s, total + 1);
  s->row_target = take(s, total + 1);
  s->row_min = take(s, R + 1);
  s->row_max = take(s, R + 1);
  s->row_group = take(s, R + 1);
  s->group_start = take(s, R + 2);
  s->group_rank = take(s, total + 1);
  int widest_row = 0;
  for (int r = 0; r < R; r++) {
    int a = s->row_start[r], b = s->row_start[r + 1], unique = 0;
    for (int p = a; p < b; p++) { /* rows are short: insertion sort */
      long key = keyed[p];
      int q = p;
      while (q > a && keyed[q - 1] > key) { keyed[q] = keyed[q - 1]; q--; }
      keyed[q] = key;
    }
    for (int p = a; p < b; p++) {
      s->row_entry[p] = (int)(keyed[p] % nz);
      unique += p == a || keyed[p] / nz != keyed[p - 1] / nz;
    }
    s->row_min[r] = b > a ? (int)(keyed[a] / nz) : 0;
    s->row_max[r] = b > a ? (int)(keyed[b - 1] / nz) : 0;
    if (unique > widest_row) widest_row = unique;
  }
  /* groups: consecutive rows whose variables together are no more than the widest row's (the rows of
     the collocation points of one knot interval) */
  int groups = 0, group_ranks = 0, width = 0;
  int *unite = malloc(sizeof(int) * (nx + 1)), *merged = malloc(sizeof(int) * (nx + 1));
  s->group_start[0] = 0;
  for (int r = 0; r < R; r++) {
    int a = s->row_start[r], b = s->row_start[r + 1];
    int m = 0, i = 0, p = a; /* merged = the group's variables and the row's */
    while (i < width || p < b) {
      int next = p < b ? (int)(keyed[p] / nz) : -1;
      if (p >= b || (i < width && unite[i] < next)) merged[m++] = unite[i++];
      else { if (i < width && unite[i] == next) i++; if (!m || merged[m - 1] != next) merged[m++] = next; p++; }
    }
    if (groups > 0 && m > widest_row) { /* close the group, start one with this row */
      memcpy(s->group_rank + group_ranks, unite, sizeof(int) * width);
      group_ranks += width;
      s->group_start[groups] = group_ranks;
      m = 0;
      for (int q = a; q < b; q++) if (!m || merged[m - 1] != (int)(keyed[q] / nz)) merged[m++] = (int)(keyed[q] / nz);
      groups++;
    }
    if (groups == 0) groups = 1;
    memcpy(unite, merged, sizeof(int) * m);
    width = m;
    s->row_group[r] = groups - 1;
  }
  if (groups > 0) {
    memcpy(s->group_rank + group_ranks, unite, sizeof(int) * width);
    group_ranks += width;
    s->group_start[groups] = group_ranks;
  }
  free(unite); free(merged);
  for (int r = 0; r < R; r++) { /* each entry's slot in its group */
    const int *g = s->group_rank + s->group_start[s->row_group[r]];
    for (int p = s->row_start[r], slot = 0; p < s->row_start[r + 1]; p++) {
      int rank = (int)(keyed[p] / nz);
      while (g[slot] != rank) slot++;
      s->row_slot[p] = slot;
    }
  }
  s->n_groups = groups;
  free(keyed);

  /* rows by their last variable (counting sort), for the interleaved order */
  int *bucket = calloc(nx + 1, sizeof(int));
  for (int r = 0; r < R; r++) bucket[s->row_max[r] + 1]++;
  for (int a = 0; a < nx; a++) bucket[a + 1] += bucket[a];
  s->by_max = take(s, R + 1);
  for (int r = 0; r < R; r++) s->by_max[bucket[s->row_max[r]]++] = r;
  free(bucket);

  /* each variable's envelope: its Hessian entries and every row it is in */
  s->var_first = take(s, nx + 1);
  for (int a = 0; a < nx; a++) s->var_first[a] = a;
  for (int k = 0; k < nz; k++) {
    int i = s->irn[k], j = s->icn[k];
    if (i < nx && j < nx) {
      int a = s->rank[i], b = s->rank[j];
      if (a > b) { int t = a; a = b; b = t; }
      if (a < s->var_first[b]) s->var_first[b] = a;
    }
  }
  for (int r = 0; r < R; r++)
    for (int p = s->row_start[r]; p < s->row_start[r + 1]; p++) {
      int rank = s->group_rank[s->group_start[s->row_group[r]] + s->row_slot[p]];
      if (s->row_min[r] < s->var_first[rank]) s->var_first[rank] = s->row_min[r];
    }

  int dim = nx + R;
  s->kept = take(s, R + 1);
  s->pos_var = take(s, nx + 1); s->pos_row = take(s, R + 1);
  s->first = take(s, dim + 1); s->env_start = take(s, dim + 1);
  int widest = 0, tallest = 0;
  for (int g = 0, r = 0; g < groups; g++) {
    int w = s->group_start[g + 1] - s->group_start[g], rows = 0;
    for (; r < R && s->row_group[r] == g; r++) rows++;
    if (w > widest) widest = w;
    if (rows > tallest) tallest = rows;
  }
  s->widest = widest;
  s->tallest = tallest;
  return 0;
}

void ma27id_(int *icntl, double *cntl) {
  memset(icntl, 0, 30 * sizeof(int));
  memset(cntl, 0, 5 * sizeof(double));
}

/* The symbolic factorization: the configured order and threshold into IKEEP (IW is IPOPT's
 * temporary one here); the structure is analysed by the first factorization, in its IW. */
void ma27ad_(int *N, int *NZ, int *IRN, int *ICN, int *IW, int *LIW, int *IKEEP, int *IW1, int *NSTEPS,
             int *IFLAG, int *ICNTL, double *CNTL, int *INFO, double *OPS) {
  (void)IRN; (void)ICN; (void)IW; (void)LIW; (void)IW1; (void)IFLAG; (void)ICNTL; (void)CNTL;
  memset(INFO, 0, 20 * sizeof(int));
  *NSTEPS = 1; *OPS = 0.0;
  /* not configured for this system */
  if (configured_nx < 0 || configured_nx > *N || KEEP_ORDER + configured_nx > 3 * *N) { INFO[0] = -1; return; }
  IKEEP[KEEP_MARK] = MARK;
  IKEEP[KEEP_NX] = configured_nx;
  store_double(IKEEP + KEEP_THRESHOLD, configured_threshold);
  store_address(IKEEP + KEEP_IW, NULL);
  IKEEP[KEEP_LIW] = 0;
  memcpy(IKEEP + KEEP_ORDER, configured_order, sizeof(int) * configured_nx);
  INFO[4] = 2 * *NZ + 5 * *N + 8; /* NRLNEC: the matrix values and the doubles of a factorization, its envelope aside */
  INFO[5] = (int)iw_needed(*N, *NZ); /* NIRNEC */
}

/* The state of the instance whose IKEEP and IW these are, in `s`, its doubles in A beyond the NZ
 * matrix values: the structure analysed into IW first if IW does not hold it yet. 0, or MA27's
 * error code (INFO[0]) with the integers needed in *needed. */
static int load_state(State *s, int N, int NZ, const int *IRN, const int *ICN, int *IW, int LIW, int *IKEEP,
                      double *A, long *needed) {
  if (IKEEP[KEEP_MARK] != MARK) return -1; /* no symbolic factorization */
  *needed = iw_needed(N, NZ);
  if (load_address(IKEEP + KEEP_IW) != (uintptr_t)IW || IKEEP[KEEP_LIW] != LIW) { /* a new IW */
    if (LIW < *needed) return -3;
    memset(s, 0, sizeof(State));
    s->n = N; s->nz = NZ; s->nx = IKEEP[KEEP_NX]; s->threshold = load_double(IKEEP + KEEP_THRESHOLD);
    s->next_int = IW + HEADER_INTS;
    s->irn = take(s, s->nz + 1); s->icn = take(s, s->nz + 1);
    for (int k = 0; k < s->nz; k++) { s->irn[k] = IRN[k] - 1; s->icn[k] = ICN[k] - 1; }
    s->order = take(s, s->nx + 1); s->rank = take(s, s->nx + 1);
    for (int a = 0; a < s->nx; a++) { s->order[a] = IKEEP[KEEP_ORDER + a]; s->rank[s->order[a]] = a; }
    if (analyse(s) != 0) return -2;
    memcpy(IW, s, sizeof(State));
    store_address(IKEEP + KEEP_IW, IW);
    IKEEP[KEEP_LIW] = LIW;
  }
  memcpy(s, IW, sizeof(State));
  bind_doubles(s, A + NZ);
  return 0;
}

/* The interleaved order, each row's envelope and the envelope's size. */
static void lay_out(State *s) {
  int nx = s->nx, R = s->n_rows, p = 0, ri = 0;
  for (int a = 0; a < nx; a++) {
    s->pos_var[a] = p++;
    for (; ri < R && s->row_max[s->by_max[ri]] == a; ri++)
      if (s->kept[s->by_max[ri]]) s->pos_row[s->by_max[ri]] = p++;
  }
  for (; ri < R; ri++) if (s->kept[s->by_max[ri]]) s->pos_row[s->by_max[ri]] = p++; /* rows without variables */
  s->m = p;
  for (int a = 0; a < nx; a++) s->first[s->pos_var[a]] = s->pos_var[s->var_first[a]];
  for (int r = 0; r < R; r++) if (s->kept[r]) s->first[s->pos_row[r]] = s->pos_var[s->row_min[r]];
  size_t size = 0;
  for (int i = 0; i < s->m; i++) { s->env_start[i] = (int)size; size += i - s->first[i]; }
  s->env_size = size + 1;
}

static void add_entry(State *s, int i, int j, double value) {
  if (i == j) { s->D[i] += value; return; }
  if (i < j) { int t = i; i = j; j = t; }
  s->env[s->env_start[i] + j - s->first[i]] += value;
}

/* LDL' in the envelope, row by row; the negative pivots, or -1 if a pivot vanishes. */
static int factor_envelope(State *s) {
  int negative = 0;
  for (int i = 0; i < s->m; i++) {
    int fi = s->first[i];
    double *Li = s->env + s->env_start[i] - fi; /* Li[j], j in [fi, i): first L_ij D_j, then L_ij */
    for (int j = fi; j < i; j++) {
      int fj = s->first[j], k0 = fi > fj ? fi : fj;
      const double *Lj = s->env + s->env_start[j] - fj;
      double t = Li[j];
      for (int k = k0; k < j; k++) t -= Li[k] * Lj[k];
      Li[j] = t;
    }
    double di = s->D[i], scale = fabs(di);
    for (int j = fi; j < i; j++) {
      double l = Li[j] / s->D[j];
      di -= Li[j] * l;
      Li[j] = l;
    }
    if (!(fabs(di) > 1e-14 * (scale > 1.0 ? scale : 1.0)) || !isfinite(di)) return -1;
    s->D[i] = di;
    negative += di < 0;
  }
  return negative;
}

static int closer_to_zero(const void *a, const void *b) {
  double da = *(const double *)a, db = *(const double *)b;
  return (da < db) - (da > db);
}

/* The rows to keep factorised: the equality rows, and the inequality rows with d_r above
 * -threshold (nearly active). If they are more than KEPT_BUDGET times the variables (iterates far
 * from an optimum, with nearly every row nearly active, whose band would be one dense block), each
 * group keeps no more than KEPT_PER_VARIABLE times its variables, the most active. */
static void keep_rows(State *s) {
  s->n_kept = 0;
  for (int r = 0; r < s->n_rows; r++) {
    s->kept[r] = !s->has_slack[r] || s->d[r] >= -s->threshold;
    s->n_kept += s->kept[r];
  }
  if (s->n_kept <= KEPT_BUDGET * s->nx) return;
  for (int r = 0; r < s->n_rows;) {
    int g = s->row_group[r], first = r, candidates = 0;
    int allowed = KEPT_PER_VARIABLE * (s->group_start[g + 1] - s->group_start[g]);
    for (; r < s->n_rows && s->row_group[r] == g; r++) {
      if (!s->has_slack[r]) allowed--;
      else candidates += s->kept[r];
    }
    if (candidates > allowed) { /* keep the `allowed` closest to zero */
      double *d = s->group_rows, cut; /* free here: the condensation uses it later */
      int c = 0;
      for (int q = first; q < r; q++) if (s->kept[q] && s->has_slack[q]) d[c++] = s->d[q];
      qsort(d, c, sizeof(double), closer_to_zero);
      cut = allowed > 0 ? d[allowed - 1] : INFINITY;
      for (int q = first, left = allowed > 0 ? allowed : 0; q < r; q++)
        if (s->kept[q] && s->has_slack[q]) s->kept[q] = s->d[q] >= cut && left-- > 0;
    }
  }
}

void ma27bd_(int *N, int *NZ, int *IRN, int *ICN, double *A, int *LA, int *IW, int *LIW, int *IKEEP,
             int *NSTEPS, int *MAXFRT, int *IW1, int *ICNTL, double *CNTL, int *INFO) {
  (void)NSTEPS; (void)IW1; (void)ICNTL; (void)CNTL;
  memset(INFO, 0, 20 * sizeof(int));
  *MAXFRT = 1;
  State state, *s = &state;
  long needed;
  int error = load_state(s, *N, *NZ, IRN, ICN, IW, *LIW, IKEEP, A, &needed);
  if (error) { INFO[0] = error; INFO[1] = error == -3 ? (int)needed : 0; return; }
  int nx = s->nx, R = s->n_rows;
  for (int r = 0; r < R; r++) s->d[r] = 0.0;
  for (int k = 0; k < s->n_slacks; k++) s->sigma[k] = s->coupling[k] = 0.0;
  for (int k = 0; k < s->nz; k++) {
    int i = s->irn[k], j = s->icn[k];
    if (i == j && i >= nx) {
      if (s->row_index[i] >= 0) s->d[s->row_index[i]] += A[k];
      else s->sigma[s->slack_number[i]] += A[k];
    } else if (i >= nx && j >= nx) {
      s->coupling[s->slack_number[i] >= 0 ? s->slack_number[i] : s->slack_number[j]] += A[k];
    }
  }
  /* slacks onto their rows; the rows to keep */
  int bad_slack = 0;
  for (int k = 0; k < s->n_slacks; k++) {
    if (!(s->sigma[k] > 0)) { bad_slack = 1; continue; }
    s->d[s->slack_row[k]] -= s->coupling[k] * s->coupling[k] / s->sigma[k];
  }
  keep_rows(s);
  lay_out(s);
  size_t la_needed = (size_t)*NZ + doubles_before_envelope(s) + s->env_size;
  if (la_needed > (size_t)*LA) { INFO[0] = -4; INFO[1] = la_needed > INT32_MAX ? INT32_MAX : (int)la_needed; return; }
  memset(s->env, 0, sizeof(double) * s->env_size);
  memset(s->D, 0, sizeof(double) * s->m);
  /* the kept part's entries */
  for (int k = 0; k < s->nz; k++) {
    int i = s->irn[k], j = s->icn[k];
    if (i < nx && j < nx) add_entry(s, s->pos_var[s->rank[i]], s->pos_var[s->rank[j]], A[k]);
  }
  int eliminated = 0;
  for (int r = 0; r < R; r++) {
    const int *ranks = s->group_rank + s->group_start[s->row_group[r]];
    for (int p = s->row_start[r]; p < s->row_start[r + 1]; p++) {
      s->row_value[p] = A[s->row_entry[p]];
      s->row_target[p] = s->pos_var[ranks[s->row_slot[p]]];
    }
    if (!s->kept[r]) { eliminated++; continue; }
    s->D[s->pos_row[r]] += s->d[r];
    for (int p = s->row_start[r]; p < s->row_start[r + 1]; p++)
      add_entry(s, s->pos_row[r], s->row_target[p], s->row_value[p]);
  }
  /* the eliminated rows' a a' / |d|, summed per group (consecutive rows) in a dense block first */
  for (int r = 0; r < R;) {
    int g = s->row_group[r], w = s->group_start[g + 1] - s->group_start[g], rows = 0;
    const int *ranks = s->group_rank + s->group_start[g];
    int first_row = r;
    for (; r < R && s->row_group[r] == g; r++) rows += !s->kept[r];
    if (!rows || !w) continue;
    /* B (rows x w, column-major): the eliminated rows scaled by sqrt(1 / |d|); G = B'B */
    double *B = s->group_rows, *G = s->group_block;
    memset(B, 0, sizeof(double) * rows * w);
    for (int q = first_row, i = 0; q < r; q++) {
      if (s->kept[q]) continue;
      double scale = sqrt(-1.0 / s->d[q]);
      for (int p = s->row_start[q]; p < s->row_start[q + 1]; p++) B[i + rows * s->row_slot[p]] += scale * s->row_value[p];
      i++;
    }
    const double one = 1.0, zero = 0.0;
    dsyrk_("L", "T", &w, &rows, &one, B, &rows, &zero, G, &w);
    for (int b = 0; b < w; b++)
      for (int a = b; a < w; a++)
        if (G[a + b * w] != 0.0) add_entry(s, s->pos_var[ranks[a]], s->pos_var[ranks[b]], G[a + b * w]);
  }
  memcpy(IW, s, sizeof(State)); /* this factorization's sizes, for the solves */
  int negative = bad_slack ? -1 : factor_envelope(s);
  if (negative < 0) { INFO[0] = 3; INFO[1] = s->n - 1; } /* singular: IPOPT perturbs the system */
  INFO[14] = negative + eliminated;
}

void ma27cd_(int *N, double *A, int *LA, int *IW, int *LIW, double *W, int *MAXFRT, double *RHS, int *IW1,
             int *NSTEPS, int *ICNTL, int *INFO) {
  (void)N; (void)LA; (void)LIW; (void)W; (void)MAXFRT; (void)IW1; (void)NSTEPS; (void)ICNTL;
  State state, *s = &state;
  memcpy(s, IW, sizeof(State));
  bind_doubles(s, A + s->nz);
  int nx = s->nx, R = s->n_rows;
  double *y = s->y;
  for (int k = 0; k < s->n_slacks; k++)
    RHS[s->row_of[s->slack_row[k]]] -= s->coupling[k] / s->sigma[k] * RHS[s->slack_index[k]];
  for (int a = 0; a < nx; a++) y[s->pos_var[a]] = RHS[s->order[a]];
  for (int r = 0; r < R; r++) {
    if (s->kept[r]) { y[s->pos_row[r]] = RHS[s->row_of[r]]; continue; }
    double br = RHS[s->row_of[r]] / s->d[r];
    for (int p = s->row_start[r]; p < s->row_start[r + 1]; p++) y[s->row_target[p]] -= s->row_value[p] * br;
  }
  for (int i = 0; i < s->m; i++) {
    const double *Li = s->env + s->env_start[i] - s->first[i];
    double t = y[i];
    for (int j = s->first[i]; j < i; j++) t -= Li[j] * y[j];
    y[i] = t;
  }
  for (int i = 0; i < s->m; i++) y[i] /= s->D[i];
  for (int i = s->m - 1; i >= 0; i--) {
    const double *Li = s->env + s->env_start[i] - s->first[i];
    for (int j = s->first[i]; j < i; j++) y[j] -= Li[j] * y[i];
  }
  for (int r = 0; r < R; r++) {
    if (s->kept[r]) { RHS[s->row_of[r]] = y[s->pos_row[r]]; continue; }
    double acc = RHS[s->row_of[r]];
    for (int p = s->row_start[r]; p < s->row_start[r + 1]; p++) acc -= s->row_value[p] * y[s->row_target[p]];
    RHS[s->row_of[r]] = acc / s->d[r];
  }
  for (int a = 0; a < nx; a++) RHS[s->order[a]] = y[s->pos_var[a]];
  for (int k = 0; k < s->n_slacks; k++)
    RHS[s->slack_index[k]] = (RHS[s->slack_index[k]] - s->coupling[k] * RHS[s->row_of[s->slack_row[k]]]) / s->sigma[k];
  memset(INFO, 0, 20 * sizeof(int));
}
