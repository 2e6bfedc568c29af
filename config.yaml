# bonepose: every knob of the Lu & O'Connor (1999) reproduction.
# Paths are relative to the project root. Units are in the key names.

# Seed of every random draw: trial k uses SeedSequence(seed).spawn(trials)[k].
seed: 1999
# Number of simulated gait trials (the paper: 20).
trials: 20

data:
  # Static (calibration) and walking trials, and the marker map (YAML).
  static: resources/opensim_subject01/subject01_static.trc
  walk: resources/opensim_subject01/subject01_walk1.trc
  marker_map: src/bonepose/data/markermaps/paper_simulation.yaml
  # The walking trial's sampling rate, checked against the file (optional).
  walk_rate_hz: 60.0
  # right | left | both (the paper: one leg, the right). The tables hold every
  # modelled side; the paper comparison, the figures and the beyond report show
  # the modelled side, and the right (the paper's) when both are modelled.
  side: right

truth:
  # One right gait cycle of the walking trial, heel strike to heel strike.
  cycle_start_s: 0.618
  cycle_end_s: 1.853
  # Zero-lag Butterworth low-pass of the experimental kinematics.
  cutoff_hz: 6.0
  filter_order: 4
  # The cycle is time-normalised onto this many frames at this rate (the paper: 47 at 50 Hz).
  frames: 47
  rate_hz: 50.0

artefact:
  # The paper's model: A sin(w t + phi) on every marker coordinate.
  model: sinusoid
  # A ~ U(0, limit) per segment kind (the paper: 3 cm thigh, 1 cm pelvis and shank).
  amplitude_max_m:
    pelvis: 0.01
    thigh: 0.03
    shank: 0.01
  # w ~ U(0, k * 2 pi * gait frequency) (the paper: k = 3).
  frequency_max_gait_multiple: 3.0
  # phi ~ U(0, phase_max_rad) (the paper: 2 pi).
  phase_max_rad: 6.283185307179586

# Reconstruction methods, by registry name (also gom_ks, gom_irls, gom_hinge, gom_sc: see beyond).
methods: [dm, som, ta, ba, gom]

# The peers, run beside the methods on the same trials (needs the peers extra):
# opensim_ik, opensim_ik_w, biorbd_lsq, biorbd_ekf. Off in the paper reproduction.
peers: []

gom:
  # W_i = I / e_i with e_i the SOM residual: trial_mean | per_frame | equal
  weighting: trial_mean
  max_iter: 50
  xtol: 1.0e-12

# Beyond the paper: does anything beat GOM? GOM's variants and the classic methods
# under three artefact models, with bootstrap CIs and Wilcoxon tests (Holm), and a
# sweep of the amplitude limit. Separate outputs; the paper's do not depend on it.
beyond:
  enabled: true
  trials: 100
  artefact_models: [sinusoid, joint_driven, rigid_cluster]
  methods: [dm, som, gom, gom_ks, gom_irls, gom_hinge]
  # rigid_cluster: the share of the amplitude budget that moves each cluster rigidly
  rigid_fraction: 0.7
  # the sweep: the sinusoid's limits times these, sweep_trials trials each
  amplitude_scales: [0.25, 0.5, 1.0, 1.5, 2.0]
  sweep_trials: 20

# How much the paper's numbers move with the draw: the default experiment (20 trials,
# the paper's methods) at each of these seeds. Per-cell mean and SD across seeds, and
# per seed whether each of the paper's orderings holds. About 10 s for 20 seeds.
seed_study:
  enabled: true
  seeds: [1999, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19]

# How a hip-centre error spreads through each method: the reconstruction model's hip centre
# moved from the truth's (by Harrington's errors at random, and by each offset along each
# pelvis axis), and DM, SOM, GOM, GOM with SCoRE's centre and the self-calibrated gom_sc on
# the same trials; with an artefact-amplitude sweep of SCoRE alone. About 30 s per artefact model.
centre_study:
  enabled: true
  trials: 100
  artefact_models: [sinusoid, joint_driven]
  offsets_m: [0.01, 0.02, 0.03]
  score_scales: [0.0, 0.1, 0.25, 0.5, 1.0]

# Does GOM on CGM1 beat Plug-in Gait's own frame-by-frame solution? The Vicon sample's CGM1
# model (realdata.pig's files), GOM's reconstruction of its movement trial as the truth, the
# paper's artefact limits, both methods on the same trials. About 2 s.
cgm1_study:
  enabled: true
  trials: 100
  artefact_models: [sinusoid, joint_driven]
  # One right gait cycle of the Vicon movement trial, heel strike to heel strike (Zeni et al. 2008's
  # method), resampled onto this many frames at this rate (the trial's own 120 Hz); truth.cutoff_hz.
  cycle_start_s: 0.25
  cycle_end_s: 1.29
  frames: 125
  rate_hz: 120.0

# Which reading of the paper's simulation reproduces its dislocations (bonepose.studies.fidelity): every
# combination of the artefact's draw, amplitude and frequency readings, the leg segments' marker
# count and cluster spread, each on the same trials (the first `sample` are the paper's 20, all of
# them the expected value), and DM's every marker triplet on the default reading. About 10 s.
fidelity:
  enabled: true
  trials: 200
  sample: 20
  markers: [4, 8, 12]
  spreads: [0.5, 1.0, 2.0]

# Real trials: bonepose GOM (both legs) beside OpenSim IK and Vicon Plug-in Gait.
realdata:
  enabled: true
  opensim:
    static: resources/opensim_subject01/subject01_static.trc
    trial: resources/opensim_subject01/subject01_walk1.trc
    marker_map: src/bonepose/data/markermaps/opensim_gait2354.yaml
    ik_reference: resources/opensim_subject01/subject01_walk1_ik_reference.mot
    body_poses: resources/opensim_subject01/subject01_walk1_body_poses_opensim46.csv
    # its force plates (OpenSim's GRF .mot), for the force-plate events
    grf: resources/opensim_subject01/subject01_walk1_grf.mot
  pig:
    static: resources/pycgm_vicon/Static_trial.c3d
    trial: resources/pycgm_vicon/Movement_trial.c3d
    marker_map: src/bonepose/data/markermaps/plugin_gait.yaml
    vsk: resources/pycgm_vicon/Test.vsk
  # the gait stage's marker preprocessing (bonepose reconstruct --filter-hz, --fill-gaps): off (null)
  # by default, as in the CLI; e.g. filter_hz: 6.0, fill_gaps: 10
  filter_hz: null
  fill_gaps: null
