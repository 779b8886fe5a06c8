# Beyond the paper: a condition whose start gait is not given (start: search, or auto on a body or
# delay the paper did not run) gets one found before its chains (reflexlib.search.start), written to
# <results>/<condition>/start.csv with the search's log beside it. A start not found within
# start_search.generations fails this job with a message naming the best distance reached; no
# start.csv is written, so no chain (and nothing downstream) runs on a non-walking start.
import json
import re


rule start:
    output:
        f"{R}/{{cond}}/start.csv",
    log:
        f"{R}/{{cond}}/start.log",
    benchmark:
        f"{R}/benchmarks/start_{{cond}}.tsv"
    wildcard_constraints:
        cond="|".join(re.escape(c) for c in FOUND_START) or "(?!)",
    params:
        settings=lambda w: json.dumps(COND[w.cond].start_settings().identity(), sort_keys=True),
    threads: WORKERS
    conda:
        ENV
    script:
        "../scripts/start.py"
