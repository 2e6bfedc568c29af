# The conformance run over the corpus's Nexus sets (`make conformance`): bonepose's Plug-in Gait against Nexus's
# own outputs in other labs' files. Paths are relative to `corpus` (../shared/data/corpus by default; the run is
# skipped with a message where it is absent). Each set: its static, its movement trials, and whether the lab
# calibrated with Plug-in Gait's foot flat (Nexus does not record it in the C3D; `bonepose conform` says when the
# stored offsets match the other setting).
corpus: ../shared/data/corpus  # relative to the repository
sets:
  - {name: "OpenMA plain", static: nexus_openma/PiG_Calibration3_noFF.c3d, trials: [nexus_openma/PiG_Motion3_noFF.c3d]}
  - {name: "OpenMA foot flat", static: nexus_openma/PiG_Calibration3_FF.c3d, trials: [nexus_openma/PiG_Motion3_FF.c3d], foot_flat: true}
  - {name: "OpenMA KAD", static: nexus_openma/PiGKad_Calibration.c3d, trials: [nexus_openma/PiGKad_Motion.c3d]}
  - {name: "OpenMA KAD, foot flat", static: nexus_openma/PiGKad_Calibration_FootFlat.c3d, trials: [nexus_openma/PiGKad_Motion_FootFlat.c3d], foot_flat: true}
  - {name: "OpenMA KAD + Med", static: nexus_openma/PiGKadMed_Calibration.c3d, trials: [nexus_openma/PiGKadMed_Motion.c3d]}
  - {name: "biomechzoo HC002D", static: nexus_biomechzoo/HC002D/Static/HC002D02.c3d, trials: [nexus_biomechzoo/HC002D/Straight/HC002D06.c3d, nexus_biomechzoo/HC002D/Turn/HC002D25.c3d], foot_flat: true}
  - {name: "biomechzoo HC033A", static: nexus_biomechzoo/HC033A/Static/HC033A01.c3d, trials: [nexus_biomechzoo/HC033A/Straight/HC033A10.c3d, nexus_biomechzoo/HC033A/Turn/HC033A22.c3d], foot_flat: true}
  - {name: "biomechzoo HC036A", static: nexus_biomechzoo/HC036A/Static/HC036A01.c3d, trials: [nexus_biomechzoo/HC036A/Straight/HC036A10.c3d, nexus_biomechzoo/HC036A/Turn/HC036A23.c3d], foot_flat: true}
  - {name: "biomechzoo HC038A", static: nexus_biomechzoo/HC038A/Static/HC038A01.c3d, trials: [nexus_biomechzoo/HC038A/Straight/HC038A11.c3d, nexus_biomechzoo/HC038A/Turn/HC038A27.c3d], foot_flat: true}
