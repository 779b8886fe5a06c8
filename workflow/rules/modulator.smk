# docs/protocol.md §2–§3: a PWLS modulator per A, then the generated gaits of each family.


rule modulator:
    input:
        lambda w: get_modulator_source(w.cond, w.seed, w.A),
    output:
        csv=f"{R}/{{cond}}/modulators/seed{{seed}}_A{{A}}.csv",
        # the fit's record (A, M, samples, speed span of the data): reflexlib.modulator.pwls.fit_record_path
        fit=f"{R}/{{cond}}/modulators/seed{{seed}}_A{{A}}.fit.json",
    log:
        f"{R}/logs/modulator_{{cond}}_seed{{seed}}_A{{A}}.log",
    wildcard_constraints:
        seed=r"\d+",
    params:
        fit=lambda w: f"A={w.A} M={COND[w.cond].M} degree={COND[w.cond].degree}",
    conda:
        ENV
    script:
        "../scripts/fit.py"


rule gaits:
    input:
        lambda w: [get_modulator(w.cond, w.seed, a) for a in A_values(w.cond)],
    output:
        f"{R}/{{cond}}/gaits/seed{{seed}}_{{family}}.csv",
    log:
        f"{R}/logs/gaits_{{cond}}_seed{{seed}}_{{family}}.log",
    benchmark:
        f"{R}/benchmarks/gaits_{{cond}}_seed{{seed}}_{{family}}.tsv"
    wildcard_constraints:
        family="|".join(FAMILIES),
        seed=r"\d+",
    params:
        cache=f"{R}/cache/gaits",
        targets=lambda w: gait_params(w.cond, w.family),
        protocol=lambda w: str(COND[w.cond].protocol),
    threads: WORKERS
    conda:
        ENV
    script:
        "../scripts/gaits.py"
