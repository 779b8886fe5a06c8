"""Rule report: REPORT.md, tables/claims.csv and manifest.json of the run
(:func:`reflexlib.report.markdown.write_report`)."""
from reflexlib.report.markdown import write_report


def main(sm):
    # When the report is made alone for an earlier run (its tables and figures made under another
    # commit), the caller can name that commit as params.started_commit; the rule does not set it.
    write_report(sm.config, sm.params.results, report=sm.output.report, claims_csv=sm.output.claims,
                 manifest_json=sm.output.manifest, started_commit=getattr(sm.params, "started_commit", None))


if __name__ == "__main__":
    main(snakemake)  # noqa: F821  (provided by Snakemake)
