"""`snakemake --cores 1 verify`: re-hash all outputs against their stage manifests; exit 1 on any change."""
import sys

from exobalance.core import provenance


def main(results_dir) -> int:
    problems, checked = provenance.verify_manifests(results_dir)
    for problem in problems:
        print(f"verify: {problem}", file=sys.stderr)
    print(f"verify: {checked} files checked, {len(problems)} problem(s)", file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(snakemake.params.results))  # noqa: F821 (injected by Snakemake)
