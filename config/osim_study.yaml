# The OpenSim-models study (`make osim-study`): on every corpus subject with its own scaled OpenSim model,
# bonepose's own model (each hip-centre rule, the anatomical and SARA's knee axes) against OpenSim's IK on the
# subject's model (solved to its optimum by bonepose.osim, with the subject's IK setup). Paths are relative to
# `corpus` (../shared/data/corpus by default; the run is skipped with a message where it is absent).
corpus: ../shared/data/corpus  # relative to the repository
subjects:
  - {name: "2014001", markers: schreiber2019, static: opensim_schreiber2019/2014001/static/2014001_ST.trc, osim: opensim_schreiber2019/2014001/scaling/2014001_scaledModelAdjusted.osim,
     trials: [{trial: opensim_schreiber2019/2014001/dynamic/2014001_C4_05.trc, setup: opensim_schreiber2019/2014001/ik/C4_05/C4_05_ikSetup.xml},
              {trial: opensim_schreiber2019/2014001/dynamic/2014001_C5_01.trc, setup: opensim_schreiber2019/2014001/ik/C5_01/C5_01_ikSetup.xml}]}
  - {name: "2014004", markers: schreiber2019, static: opensim_schreiber2019/2014004/static/2014004_ST.trc, osim: opensim_schreiber2019/2014004/scaling/2014004_scaledModelAdjusted.osim,
     trials: [{trial: opensim_schreiber2019/2014004/dynamic/2014004_C4_02.trc, setup: opensim_schreiber2019/2014004/ik/C4_02/C4_02_ikSetup.xml},
              {trial: opensim_schreiber2019/2014004/dynamic/2014004_C5_01.trc, setup: opensim_schreiber2019/2014004/ik/C5_01/C5_01_ikSetup.xml}]}
  - {name: "2014007", markers: schreiber2019, static: opensim_schreiber2019/2014007/static/2014007_ST.trc, osim: opensim_schreiber2019/2014007/scaling/2014007_scaledModelAdjusted.osim,
     trials: [{trial: opensim_schreiber2019/2014007/dynamic/2014007_C4_04.trc, setup: opensim_schreiber2019/2014007/ik/C4_04/C4_04_ikSetup.xml},
              {trial: opensim_schreiber2019/2014007/dynamic/2014007_C5_04.trc, setup: opensim_schreiber2019/2014007/ik/C5_04/C5_04_ikSetup.xml}]}
  - {name: "2014014", markers: schreiber2019, static: opensim_schreiber2019/2014014/static/2014014_ST.trc, osim: opensim_schreiber2019/2014014/scaling/2014014_scaledModelAdjusted.osim,
     trials: [{trial: opensim_schreiber2019/2014014/dynamic/2014014_C4_05.trc, setup: opensim_schreiber2019/2014014/ik/C4_05/C4_05_ikSetup.xml},
              {trial: opensim_schreiber2019/2014014/dynamic/2014014_C5_04.trc, setup: opensim_schreiber2019/2014014/ik/C5_04/C5_04_ikSetup.xml}]}
  - {name: "subject01 (Gait2392)", markers: opensim_gait2354, static: opensim_gait2392_subject01/subject01_static.trc, osim: opensim_gait2392_subject01/subject01_simbody.osim,
     trials: [{trial: opensim_gait2392_subject01/subject01_walk1.trc, setup: opensim_gait2392_subject01/subject01_Setup_IK.xml}]}
# How GOM's weighting changes OpenSim IK's answer under the paper's simulated artefact: on one subject's walk
# (its IK as the truth), `trials` artefact draws from `seed`, each solved with the setup's weights and with GOM's.
weighting: {subject: "2014001", trial: 0, trials: 20, seed: 1999}
