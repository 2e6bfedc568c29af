# The marker set of bonepose's reproduction of Lu & O'Connor (1999), right leg.
#
# The paper does not list its marker set. Its SOM needs "at least three markers
# per segment"; subject01's walking clusters have exactly three, for which SOM is
# hardly better than DM. As in the Helen Hayes / Plug-in Gait practice of keeping
# the lateral knee and ankle markers on during walking, the simulation keeps the
# lateral epicondyle on the thigh and the lateral malleolus on the shank, so each
# leg segment carries four markers. The walking trial lacks those two; the truth's
# GOM treats them as missing (see bonepose.truth).
name: Lu & O'Connor reproduction (subject01 clusters + lateral knee and ankle)
pelvis:
  cluster: [R.ASIS, L.ASIS, V.Sacral]
  landmarks: {asis_r: R.ASIS, asis_l: L.ASIS, sacrum: V.Sacral}
right:
  thigh:
    cluster: [R.Thigh.Upper, R.Thigh.Front, R.Thigh.Rear, R.Knee.Lat]
    landmarks: {epicondyle_lat: R.Knee.Lat, epicondyle_med: R.Knee.Med}
  shank:
    cluster: [R.Shank.Upper, R.Shank.Front, R.Shank.Rear, R.Ankle.Lat]
    landmarks: {malleolus_lat: R.Ankle.Lat, malleolus_med: R.Ankle.Med}
