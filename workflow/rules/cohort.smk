# The cohort workflow's rules (the sheets, lists and helpers: cohort_common.smk). Every rule of one subject is in
# the group `cohort_subject`, so a cluster runs a subject in one job (and the cohort's tables in another).


wildcard_constraints:
    subject="|".join(map(re.escape, SUBJECT)),
    trial=r"[A-Za-z0-9][A-Za-z0-9_.-]*",


rule cohort_calibrate:
    """A subject's model from its static trial (and its functional trial for functional centres)."""
    input:
        static=lambda wc: str(SUBJECT[wc.subject].static),
        marker_map=lambda wc: str(SUBJECT[wc.subject].marker_map),
        functional=lambda wc: optional(SUBJECT[wc.subject].functional),
        vsk=lambda wc: optional(SUBJECT[wc.subject].vsk),
    output:
        expand("{cr}/{{subject}}/{f}", cr=CR, f=CALIBRATION_OUTPUTS),
    params:
        hip=lambda wc: SUBJECT[wc.subject].hip_centre,
        side=lambda wc: SUBJECT[wc.subject].side,
        feet=lambda wc: SUBJECT[wc.subject].feet,
        code=cohort_code("cohort_calibrate"),
    group:
        "cohort_subject"
    threads: 1
    resources:
        mem_mb=1500,
        runtime=10,
        cpus_per_task=1,
    log:
        f"{CR}/logs/calibrate/{{subject}}.log",
    benchmark:
        f"{CR}/.benchmarks/calibrate/{{subject}}.tsv"
    script:
        "../scripts/cohort_calibrate.py"


rule cohort_reconstruct:
    """One trial by the config's method with its subject's model: poses, angles, events, cycles, spatio-temporal."""
    input:
        model=f"{CR}/{{subject}}/model.json",
        trial=lambda wc: str(TRIAL[(wc.subject, wc.trial)].file),
        marker_map=lambda wc: str(SUBJECT[wc.subject].marker_map),
        grf=lambda wc: optional(TRIAL[(wc.subject, wc.trial)].grf),
    output:
        expand("{cr}/{{subject}}/{{trial}}/{f}", cr=CR, f=TRIAL_FILES),
    params:
        method=COHORT["method"],
        filter_hz=COHORT.get("filter_hz"),
        fill_gaps=COHORT.get("fill_gaps"),
        code=cohort_code("cohort_reconstruct"),
    group:
        "cohort_subject"
    threads: 1
    resources:
        mem_mb=1500,
        runtime=10,
        cpus_per_task=1,
    log:
        f"{CR}/logs/reconstruct/{{subject}}/{{trial}}.log",
    benchmark:
        f"{CR}/.benchmarks/reconstruct/{{subject}}/{{trial}}.tsv"
    script:
        "../scripts/cohort_reconstruct.py"


# A subject's record and summary jobs write one file per trial or condition of theirs, so each subject has
# its own two rules (cohort_record_<subject>, cohort_subject_<subject>), made in a loop.
for _s in SUBJECT:

    rule:
        """A subject's trials' Rerun recordings, one .rrd per trial, in one job."""
        name:
            f"cohort_record_{_s}"
        input:
            trial_outputs(_s),
        output:
            [f"{CR}/{_s}/{t.trial}/recording.rrd" for t in TRIALS_OF[_s]],
        params:
            folders=[f"{CR}/{_s}/{t.trial}" for t in TRIALS_OF[_s]],
            code=cohort_code("cohort_record"),
        group:
            "cohort_subject"
        threads: 1
        resources:
            mem_mb=1500,
            runtime=10,
            cpus_per_task=1,
        log:
            f"{CR}/logs/record/{_s}.log",
        benchmark:
            f"{CR}/.benchmarks/record/{_s}.tsv"
        script:
            "../scripts/cohort_record.py"

    rule:
        """A subject's cycles averaged per condition, its spatio-temporal and kinematic summaries, and a report figure per condition."""
        name:
            f"cohort_subject_{_s}"
        input:
            trial_outputs(_s),
        output:
            tables=[f"{CR}/{_s}/{f}" for f in SUBJECT_TABLES],
            figures=[
                report(
                    f"{CR}/{_s}/kinematics_{c}.png",
                    caption="../report/cohort_subject.rst",
                    category="Subjects",
                    subcategory=_s,
                    labels={"subject": _s, "condition": c},
                )
                for c in CONDITIONS_OF[_s]
            ],
            svg=[f"{CR}/{_s}/kinematics_{c}.svg" for c in CONDITIONS_OF[_s]],
        params:
            subject=_s,
            trials=[(t.trial, t.condition, f"{CR}/{_s}/{t.trial}") for t in TRIALS_OF[_s]],
            conditions=CONDITIONS_OF[_s],
            code=cohort_code("cohort_subject"),
        group:
            "cohort_subject"
        threads: 1
        resources:
            mem_mb=1500,
            runtime=10,
            cpus_per_task=1,
        log:
            f"{CR}/logs/subject/{_s}.log",
        benchmark:
            f"{CR}/.benchmarks/subject/{_s}.tsv"
        script:
            "../scripts/cohort_subject.py"


rule cohort_tables:
    """The cohort's tables: spatio-temporal and kinematic summaries per subject and condition, and every trial's counts."""
    input:
        subjects=[f"{CR}/{s}/{f}" for s in SUBJECT for f in SUBJECT_TABLES],
        summaries=[f"{CR}/{s}/{t.trial}/summary.json" for s in SUBJECT for t in TRIALS_OF[s]],
    output:
        spatiotemporal=report(f"{CR}/tables/spatiotemporal.csv", caption="../report/cohort_spatiotemporal.rst", category="Cohort"),
        kinematics=report(f"{CR}/tables/kinematics.csv", caption="../report/cohort_kinematics.rst", category="Cohort"),
        trials=report(f"{CR}/tables/trials.csv", caption="../report/cohort_trials.rst", category="Cohort"),
    params:
        subjects=list(SUBJECT),
        trials=[(t.subject, t.trial, t.condition, str(t.file)) for t in TRIAL_ROWS],
        results=lambda wc, input: str(Path(input.subjects[0]).parents[1]),
        code=cohort_code("cohort_tables"),
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
        cpus_per_task=1,
    log:
        f"{CR}/logs/cohort_tables.log",
    benchmark:
        f"{CR}/.benchmarks/cohort_tables.tsv"
    script:
        "../scripts/cohort_tables.py"


rule cohort_cgm1:
    """A `model: cgm1` subject's trial through Plug-in Gait's CGM1, frame by frame: angles.csv, angles.c3d, summary.json."""
    input:
        static=lambda wc: str(SUBJECT[wc.subject].static),
        trial=lambda wc: str(TRIAL[(wc.subject, wc.trial)].file),
        marker_map=lambda wc: str(SUBJECT[wc.subject].marker_map),
        vsk=lambda wc: optional(SUBJECT[wc.subject].vsk),
    output:
        expand("{cr}/{{subject}}/{{trial}}/cgm1/{f}", cr=CR, f=CGM1_OUTPUTS),
    params:
        foot_flat=lambda wc: SUBJECT[wc.subject].foot_flat == "yes",
        code=cohort_code("cohort_cgm1"),
    group:
        "cohort_subject"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
        cpus_per_task=1,
    log:
        f"{CR}/logs/cgm1/{{subject}}/{{trial}}.log",
    benchmark:
        f"{CR}/.benchmarks/cgm1/{{subject}}/{{trial}}.tsv"
    script:
        "../scripts/cohort_cgm1.py"


rule cohort_conformance:
    """A trial's CGM1 against the Nexus outputs of its reference C3D (bonepose conform)."""
    input:
        static=lambda wc: str(SUBJECT[wc.subject].static),
        trial=lambda wc: str(TRIAL[(wc.subject, wc.trial)].file),
        reference=lambda wc: str(TRIAL[(wc.subject, wc.trial)].reference),
        marker_map=lambda wc: str(SUBJECT[wc.subject].marker_map),
        vsk=lambda wc: optional(SUBJECT[wc.subject].vsk),
    output:
        expand("{cr}/{{subject}}/{{trial}}/conformance/{f}", cr=CR, f=CONFORM_OUTPUTS),
    params:
        foot_flat=lambda wc: SUBJECT[wc.subject].foot_flat == "yes",
        code=cohort_code("cohort_conformance"),
    group:
        "cohort_subject"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
        cpus_per_task=1,
    log:
        f"{CR}/logs/conformance/{{subject}}/{{trial}}.log",
    benchmark:
        f"{CR}/.benchmarks/conformance/{{subject}}/{{trial}}.tsv"
    script:
        "../scripts/cohort_conformance.py"


rule cohort_conformance_table:
    """The cohort's conformance with Nexus: every referenced trial's table, and a figure."""
    input:
        [f"{CR}/{t.subject}/{t.trial}/conformance/conformance.csv" for t in REFERENCED],
    output:
        table=report(f"{CR}/tables/conformance.csv", caption="../report/cohort_conformance.rst", category="Cohort"),
        figure=report(f"{CR}/figures/conformance.png", caption="../report/cohort_conformance_fig.rst", category="Cohort"),
        svg=f"{CR}/figures/conformance.svg",
    params:
        trials=[(t.subject, t.trial, f"{CR}/{t.subject}/{t.trial}/conformance") for t in REFERENCED],
        code=cohort_code("cohort_conformance_table"),
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
        cpus_per_task=1,
    log:
        f"{CR}/logs/cohort_conformance.log",
    benchmark:
        f"{CR}/.benchmarks/cohort_conformance.tsv"
    script:
        "../scripts/cohort_conformance_table.py"


rule cohort_osim:
    """A trial of a subject with its own OpenSim model (`osim`): OpenSim's IK on it, to its optimum (bonepose reconstruct --osim)."""
    input:
        osim=lambda wc: str(SUBJECT[wc.subject].osim),
        trial=lambda wc: str(TRIAL[(wc.subject, wc.trial)].file),
        setup=lambda wc: optional(TRIAL[(wc.subject, wc.trial)].ik_setup),
    output:
        expand("{cr}/{{subject}}/{{trial}}/osim/{f}", cr=CR, f=OSIM_OUTPUTS),
    params:
        code=cohort_code("cohort_osim"),
    group:
        "cohort_subject"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
        cpus_per_task=1,
    log:
        f"{CR}/logs/osim/{{subject}}/{{trial}}.log",
    benchmark:
        f"{CR}/.benchmarks/osim/{{subject}}/{{trial}}.tsv"
    script:
        "../scripts/cohort_osim.py"


rule cohort_osim_conformance:
    """A trial's IK on its subject's OpenSim model against its reference .mot (bonepose.osim.conform)."""
    input:
        osim=lambda wc: str(SUBJECT[wc.subject].osim),
        ik=f"{CR}/{{subject}}/{{trial}}/osim/ik.mot",
        reference=lambda wc: str(TRIAL[(wc.subject, wc.trial)].reference),
    output:
        f"{CR}/{{subject}}/{{trial}}/osim/osim_conformance.csv",
    params:
        code=cohort_code("cohort_osim_conformance"),
    group:
        "cohort_subject"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
        cpus_per_task=1,
    log:
        f"{CR}/logs/osim_conformance/{{subject}}/{{trial}}.log",
    benchmark:
        f"{CR}/.benchmarks/osim_conformance/{{subject}}/{{trial}}.tsv"
    script:
        "../scripts/cohort_osim_conformance.py"


rule cohort_osim_conformance_table:
    """The cohort's OpenSim IK against its references: every referenced trial's rows in one table."""
    input:
        [f"{CR}/{t.subject}/{t.trial}/osim/osim_conformance.csv" for t in OSIM_REFERENCED],
    output:
        report(f"{CR}/tables/osim_conformance.csv", caption="../report/cohort_osim_conformance.rst", category="Cohort"),
    params:
        trials=[(t.subject, t.trial) for t in OSIM_REFERENCED],
        code=cohort_code("cohort_osim_conformance_table"),
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
        cpus_per_task=1,
    log:
        f"{CR}/logs/cohort_osim_conformance.log",
    benchmark:
        f"{CR}/.benchmarks/cohort_osim_conformance.tsv"
    script:
        "../scripts/cohort_osim_conformance_table.py"
