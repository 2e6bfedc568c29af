# OpenSim Gait2354 marker set, as in OpenSim's example subject01.
# The knee and ankle landmarks are in the static trial only.
# DM builds its frame from the first three cluster markers, in this order.
name: OpenSim Gait2354 (subject01)
pelvis:
  cluster: [R.ASIS, L.ASIS, V.Sacral]
  landmarks: {asis_r: R.ASIS, asis_l: L.ASIS, sacrum: V.Sacral}
right:
  thigh:
    cluster: [R.Thigh.Upper, R.Thigh.Front, R.Thigh.Rear]
    landmarks: {epicondyle_lat: R.Knee.Lat, epicondyle_med: R.Knee.Med}
  shank:
    cluster: [R.Shank.Upper, R.Shank.Front, R.Shank.Rear]
    landmarks: {malleolus_lat: R.Ankle.Lat, malleolus_med: R.Ankle.Med}
left:
  thigh:
    cluster: [L.Thigh.Upper, L.Thigh.Front, L.Thigh.Rear]
    landmarks: {epicondyle_lat: L.Knee.Lat, epicondyle_med: L.Knee.Med}
  shank:
    cluster: [L.Shank.Upper, L.Shank.Front, L.Shank.Rear]
    landmarks: {malleolus_lat: L.Ankle.Lat, malleolus_med: L.Ankle.Med}
