# The marker set of Schreiber & Moissenet (2019), Sci Data 6:111 (ISB-style anatomical landmarks, no clusters):
# IAS/IPS the anterior and posterior superior iliac spines, FTC the greater trochanter, FLE/FME the lateral and
# medial femoral epicondyles, FAX the fibula's head, TTC the tibial tuberosity, FAL/TAM the lateral and medial
# malleoli, FCC the calcaneus, FM1/FM2/FM5 the first, second and fifth metatarsal heads.
# Every marker is on the skin over a landmark, in the static and the walks alike.
name: Schreiber & Moissenet 2019
pelvis:
  cluster: [R_IAS, L_IAS, R_IPS, L_IPS]
  landmarks: {asis_r: R_IAS, asis_l: L_IAS, psis_r: R_IPS, psis_l: L_IPS}
right:
  thigh:
    cluster: [R_FTC, R_FLE, R_FME]
    landmarks: {epicondyle_lat: R_FLE, epicondyle_med: R_FME}
  shank:
    cluster: [R_FAX, R_TTC, R_FAL, R_TAM]
    landmarks: {malleolus_lat: R_FAL, malleolus_med: R_TAM}
  foot:
    cluster: [R_FCC, R_FM1, R_FM2, R_FM5]
    landmarks: {heel: R_FCC, toe: R_FM2}
left:
  thigh:
    cluster: [L_FTC, L_FLE, L_FME]
    landmarks: {epicondyle_lat: L_FLE, epicondyle_med: L_FME}
  shank:
    cluster: [L_FAX, L_TTC, L_FAL, L_TAM]
    landmarks: {malleolus_lat: L_FAL, malleolus_med: L_TAM}
  foot:
    cluster: [L_FCC, L_FM1, L_FM2, L_FM5]
    landmarks: {heel: L_FCC, toe: L_FM2}
