# The peers on the paper's benchmark (config `peers: [...]`, the peers extra):
# OpenSim IK and biorbd on the same simulated trials, from models generated
# from our calibration. Each writes our pose schema, so errors, tables and
# figures take them as they take the methods.
rule peer_models:
    """The OpenSim (.osim) and biorbd (.bioMod) models generated from model.json."""
    input:
        model=rules.calibrate.output.model,
    output:
        osim="results/peers/model.osim",
        biomod="results/peers/model.bioMod",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
        cpus_per_task=1,
    log:
        log_of("peers/models"),
    benchmark:
        bench_of("peers/models")
    params:
        code=code("peer_models"),
    script:
        "../scripts/peer_models.py"


rule peer:
    """One trial reconstructed by one peer."""
    input:
        model=rules.calibrate.output.model,
        osim=rules.peer_models.output.osim,
        markers="results/trials/{trial}/markers.parquet",
    output:
        poses="results/reconstructions/{peer}/{trial}.parquet",
    threads: 1
    resources:
        mem_mb=2000,
        runtime=15,
        cpus_per_task=1,
    log:
        log_of("peers/{peer}/{trial}"),
    benchmark:
        bench_of("peers/{peer}/{trial}")
    params:
        gom=config["gom"],
        code=code("peer"),
    script:
        "../scripts/peer.py"


rule speed:
    """frames/s of every method and peer, timed in one process on the same frames."""
    input:
        unpack(by_method("results/reconstructions/{method}/{trial}.parquet", ALL_METHODS, TRIALS[:1])),
        model=rules.calibrate.output.model,
        trials=expand("results/trials/{trial}/markers.parquet", trial=TRIALS),
    output:
        speed=report("results/tables/speed.csv", caption="../report/speed.rst", category="Tables"),
    # two cores (capped at --cores), so that on a 2-core machine no other job
    # runs beside the timings, which are single-threaded
    threads: 2
    resources:
        mem_mb=3000,
        runtime=30,
        cpus_per_task=1,
    log:
        log_of("speed"),
    benchmark:
        bench_of("speed")
    params:
        methods=METHODS,
        peers=PEERS,
        gom=config["gom"],
        repeats=config["speed_repeats"],
        code=code("speed"),
    script:
        "../scripts/speed.py"


rule peer_agreement:
    """Each peer's joint angles and objective beside GOM's, over every frame of every trial."""
    input:
        unpack(by_method("results/angles/{method}/{trial}.csv", ["gom"] + PEERS, prefix="angles_")),
        unpack(by_method("results/reconstructions/{method}/{trial}.parquet", ["gom"] + PEERS, prefix="poses_")),
    output:
        agreement=report("results/tables/peer_agreement.csv", caption="../report/peer_agreement.rst", category="Tables"),
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
        cpus_per_task=1,
    log:
        log_of("peers/agreement"),
    benchmark:
        bench_of("peers/agreement")
    params:
        methods=["gom"] + PEERS,
        side=REPORT_SIDE,
        code=code("peer_agreement"),
    script:
        "../scripts/peer_agreement.py"
