# OpenSim Gait2354 marker set, as in OpenSim's example subject01.
# The knee and ankle landmarks are in the static trial only.
# DM builds its frame from the first three cluster markers, in this order.
# The feet are used only when asked (bonepose reconstruct --feet ball|hinge).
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
  foot:
    cluster: [R.Heel, R.Midfoot.Sup, R.Midfoot.Lat, R.Toe.Tip]
    landmarks: {heel: R.Heel, toe: R.Toe.Tip}
left:
  thigh:
    cluster: [L.Thigh.Upper, L.Thigh.Front, L.Thigh.Rear]
    landmarks: {epicondyle_lat: L.Knee.Lat, epicondyle_med: L.Knee.Med}
  shank:
    cluster: [L.Shank.Upper, L.Shank.Front, L.Shank.Rear]
    landmarks: {malleolus_lat: L.Ankle.Lat, malleolus_med: L.Ankle.Med}
  foot:
    cluster: [L.Heel, L.Midfoot.Sup, L.Midfoot.Lat, L.Toe.Tip]
    landmarks: {heel: L.Heel, toe: L.Toe.Tip}
