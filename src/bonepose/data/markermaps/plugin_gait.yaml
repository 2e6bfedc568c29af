# Vicon Plug-in Gait lower body. It has no medial knee or ankle markers, so the
# knee and ankle widths stand in for them (see bonepose.io.markermap): set width_m
# here, or pass the subject's .vsk to `bonepose reconstruct --vsk`. The widths below
# are those of resources/pycgm_vicon/Test.vsk.
# Thigh and shank carry two markers each (THI wand + KNE, TIB wand + ANK): SOM, DM, TA
# and BA cannot define those frames; GOM can, through the hip and knee constraints.
name: Vicon Plug-in Gait (lower body)
marker_diameter_m: 0.014
pelvis:
  cluster: [RASI, LASI, RPSI, LPSI]
  landmarks: {asis_r: RASI, asis_l: LASI, psis_r: RPSI, psis_l: LPSI}
right:
  thigh:
    cluster: [RTHI, RKNE]
    landmarks: {epicondyle_lat: RKNE}
    width_m: 0.144
  shank:
    cluster: [RTIB, RANK]
    landmarks: {malleolus_lat: RANK}
    width_m: 0.085
  foot:
    cluster: [RHEE, RTOE]
    landmarks: {heel: RHEE, toe: RTOE}
left:
  thigh:
    cluster: [LTHI, LKNE]
    landmarks: {epicondyle_lat: LKNE}
    width_m: 0.144
  shank:
    cluster: [LTIB, LANK]
    landmarks: {malleolus_lat: LANK}
    width_m: 0.085
  foot:
    cluster: [LHEE, LTOE]
    landmarks: {heel: LHEE, toe: LTOE}
