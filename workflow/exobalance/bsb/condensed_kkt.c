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
 * Each factorization's state is kept by IPOPT's own arrays (IKEEP, IW), so several IPOPT
 * instances in one process keep theirs apart. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

extern void dsyrk_(const char *uplo, const char *trans, const int *n, const int *k, const double *alpha,
                   const double *a, const int *lda, const double *beta, double *c, const int *ldc);

#define RECENT 16 /* states kept alive: IPOPT builds a new solver object per solve */
#define KEPT_BUDGET 2 /* kept rows beyond this times the variables: the iterate is far from an optimum */
#define KEPT_PER_VARIABLE 2 /* then the most rows kept per group: this times its variables */

typedef struct {
  int n, nz, nx, n_rows, n_groups, m;
  double threshold;                      /* rows with d_r above -threshold stay factorised */
  int *irn, *icn;                        /* the structure, 0-based */
  int *order, *rank;                     /* rank -> variable, variable -> rank */
  int *var_first;                        /* per rank: lowest rank in its envelope */
  int *row_of, *row_index;               /* row number -> KKT index; KKT index -> row number or -1 */
  int n_slacks, *slack_index, *slack_row, *slack_number; /* per slack: KKT index, row; KKT index -> slack */
  char *has_slack;                       /* per row: whether a slack is eliminated onto it */
  int *row_min, *row_max;                /* per row: lowest and highest rank it touches */
  int *by_max;                           /* rows sorted by row_max */
  int *row_start, *row_slot;             /* per row: the group slot of each of its entries */
  int *row_entry;                        /* ... and the entry's index in A */
  double *row_value;                     /* ... and its value (per factorization) */
  int *row_target;                       /* ... and its variable's envelope position (per factorization) */
  int *row_group, *group_start, *group_rank; /* per group: the ranks of its variables */
  /* per factorization */
  double *d, *sigma, *coupling;          /* per row: effective diagonal; per slack: diagonal, coupling */
  char *kept;
  int *pos_var, *pos_row, *first, *env_start;
  double *env, *D, *group_block, *group_rows;
  size_t env_size;
  int n_kept;
} State;

static int configured_nx = -1;
static int *configured_order = NULL;
static double configured_threshold = 1e-5;
static State *recent[RECENT];
static int recent_next = 0;

/* The next solves' variables: their number, their factorization order, the elimination threshold. */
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

static void free_state(State *s) {
  if (!s) return;
  void *arrays[] = {s->irn, s->icn, s->order, s->rank, s->var_first, s->row_of, s->row_index, s->slack_index,
                    s->slack_row, s->slack_number, s->has_slack,
                    s->row_min, s->row_max, s->by_max, s->row_start, s->row_slot, s->row_entry, s->row_value, s->row_target, s->row_group,
                    s->group_start, s->group_rank, s->d, s->sigma, s->coupling, s->kept, s->pos_var, s->pos_row,
                    s->first, s->env_start, s->env, s->D, s->group_block, s->group_rows};
  for (size_t k = 0; k < sizeof(arrays) / sizeof(arrays[0]); k++) free(arrays[k]);
  free(s);
}

static void keep_pointer(int *array, State *s) { memcpy(array, &s, sizeof(s)); }
static State *pointer_in(const int *array) { State *s; memcpy(&s, array, sizeof(s)); return s; }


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
  s->row_index = malloc(sizeof(int) * n);
  s->slack_number = malloc(sizeof(int) * n);
  s->slack_index = malloc(sizeof(int) * n);
  s->slack_row = malloc(sizeof(int) * n);
  s->n_rows = s->n_slacks = 0;
  for (int i = 0; i < n; i++) s->row_index[i] = s->slack_number[i] = -1;
  for (int i = nx; i < n; i++) {
    int j = partner[i], alone = var_links[i] == 0 && !several[i] && j >= 0;
    int partner_alone = j >= 0 && var_links[j] == 0 && !several[j];
    if (alone && (!partner_alone || i < j)) s->slack_index[s->slack_number[i] = s->n_slacks++] = i;
    else s->row_index[i] = s->n_rows++;
  }
  int bad = 0;
  s->row_of = malloc(sizeof(int) * (s->n_rows + 1));
  s->has_slack = calloc(s->n_rows + 1, 1);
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
  s->row_start = malloc(sizeof(int) * (R + 1));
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
  s->row_entry = malloc(sizeof(int) * (total > 0 ? total : 1));
  s->row_slot = malloc(sizeof(int) * (total > 0 ? total : 1));
  s->row_value = malloc(sizeof(double) * (total > 0 ? total : 1));
  s->row_target = malloc(sizeof(int) * (total > 0 ? total : 1));
  s->row_min = malloc(sizeof(int) * (R + 1));
  s->row_max = malloc(sizeof(int) * (R + 1));
  s->row_group = malloc(sizeof(int) * (R + 1));
  s->group_start = malloc(sizeof(int) * (R + 2));
  s->group_rank = malloc(sizeof(int) * (total + 1));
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
  s->by_max = malloc(sizeof(int) * (R + 1));
  for (int r = 0; r < R; r++) s->by_max[bucket[s->row_max[r]]++] = r;
  free(bucket);

  /* each variable's envelope: its Hessian entries and every row it is in */
  s->var_first = malloc(sizeof(int) * (nx > 0 ? nx : 1));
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
  s->d = malloc(sizeof(double) * (R + 1)); s->kept = malloc(R + 1);
  s->sigma = malloc(sizeof(double) * (s->n_slacks + 1)); s->coupling = malloc(sizeof(double) * (s->n_slacks + 1));
  s->pos_var = malloc(sizeof(int) * (nx + 1)); s->pos_row = malloc(sizeof(int) * (R + 1));
  s->first = malloc(sizeof(int) * (dim + 1)); s->env_start = malloc(sizeof(int) * (dim + 1));
  s->D = malloc(sizeof(double) * (dim + 1));
  int widest = 0, tallest = 0;
  for (int g = 0, r = 0; g < groups; g++) {
    int w = s->group_start[g + 1] - s->group_start[g], rows = 0;
    for (; r < R && s->row_group[r] == g; r++) rows++;
    if (w > widest) widest = w;
    if (rows > tallest) tallest = rows;
  }
  s->group_block = malloc(sizeof(double) * ((size_t)widest * widest + 1));
  s->group_rows = malloc(sizeof(double) * ((size_t)widest * tallest + 1));
  return 0;
}

void ma27id_(int *icntl, double *cntl) {
  memset(icntl, 0, 30 * sizeof(int));
  memset(cntl, 0, 5 * sizeof(double));
}

void ma27ad_(int *N, int *NZ, int *IRN, int *ICN, int *IW, int *LIW, int *IKEEP, int *IW1, int *NSTEPS,
             int *IFLAG, int *ICNTL, double *CNTL, int *INFO, double *OPS) {
  (void)IW; (void)LIW; (void)IW1; (void)IFLAG; (void)ICNTL; (void)CNTL;
  memset(INFO, 0, 20 * sizeof(int));
  *NSTEPS = 1; *OPS = 0.0;
  if (configured_nx < 0 || configured_nx > *N) { INFO[0] = -1; return; } /* not configured for this system */
  State *s = calloc(1, sizeof(State));
  s->n = *N; s->nz = *NZ; s->nx = configured_nx; s->threshold = configured_threshold;
  s->irn = malloc(sizeof(int) * (s->nz + 1)); s->icn = malloc(sizeof(int) * (s->nz + 1));
  for (int k = 0; k < s->nz; k++) { s->irn[k] = IRN[k] - 1; s->icn[k] = ICN[k] - 1; }
  s->order = malloc(sizeof(int) * (s->nx + 1)); s->rank = malloc(sizeof(int) * (s->nx + 1));
  for (int a = 0; a < s->nx; a++) { s->order[a] = configured_order[a]; s->rank[configured_order[a]] = a; }
  if (analyse(s) != 0) { free_state(s); INFO[0] = -2; return; }
  free_state(recent[recent_next]);
  recent[recent_next] = s;
  recent_next = (recent_next + 1) % RECENT;
  keep_pointer(IKEEP, s);
  INFO[4] = s->nz; /* NRLNEC: IPOPT keeps only the matrix values in A */
  INFO[5] = s->nz + 4; /* NIRNEC: room for the state's pointer in IW */
}

/* The interleaved order, each row's envelope and the envelope's storage. */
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
  if (size + 1 > s->env_size) { free(s->env); s->env_size = 2 * (size + 1); s->env = malloc(sizeof(double) * s->env_size); }
  memset(s->env, 0, sizeof(double) * (size + 1));
  memset(s->D, 0, sizeof(double) * s->m);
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
  (void)N; (void)NZ; (void)IRN; (void)ICN; (void)LA; (void)LIW; (void)NSTEPS; (void)IW1; (void)ICNTL; (void)CNTL;
  State *s = pointer_in(IKEEP);
  keep_pointer(IW, s);
  memset(INFO, 0, 20 * sizeof(int));
  *MAXFRT = 1;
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
  int negative = bad_slack ? -1 : factor_envelope(s);
  if (negative < 0) { INFO[0] = 3; INFO[1] = s->n - 1; } /* singular: IPOPT perturbs the system */
  INFO[14] = negative + eliminated;
}

void ma27cd_(int *N, double *A, int *LA, int *IW, int *LIW, double *W, int *MAXFRT, double *RHS, int *IW1,
             int *NSTEPS, int *ICNTL, int *INFO) {
  (void)N; (void)A; (void)LA; (void)LIW; (void)W; (void)MAXFRT; (void)IW1; (void)NSTEPS; (void)ICNTL;
  State *s = pointer_in(IW);
  int nx = s->nx, R = s->n_rows;
  double *y = malloc(sizeof(double) * (s->m + 1));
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
  free(y);
  memset(INFO, 0, 20 * sizeof(int));
}
