# The 25 muscle bundles of the thesis, Tables 5 and 6, in the thesis numbering and order.
# L0: optimal length [mm]; F0: peak isometric force [N] (both from Holzbaur et al. 2005, the
# thesis' ref. [21]); pennation [deg] is informational (the model disregards it, thesis 2.3.4).
# P1 [mm] is on the origin body, P2 [mm] on the insertion body, as the tables print them: measured
# from the body's proximal condyle (geometry.yaml, muscle_points_from: the loader adds the
# condyle's Table 4 position, ulna (0, +16, 0), radius and hand (0, -16, 0)); right arm,
# reference lengths of geometry.yaml. "trunk" is the fixed shoulder frame.
# Where the thesis prints a spread ("2.4 +- 6", "< 15") the central value is kept in
# pennation_deg and the printed text in pennation_note.
source: "Thesis Table 5 (muscles 1-14) and Table 6 (muscles 15-25)"
muscles:
  - {number: 1, name: coracobrachialis, label: "Coracobrachialis", origin: trunk, insertion: humerus,
     L0_mm: 197, F0_N: 242.5, pennation_deg: 27, P1_mm: [20, 30, 35], P2_mm: [174, 21, 0]}
  - {number: 2, name: deltoid_anterior, label: "Deltoid - Anterior Fascicles", origin: trunk, insertion: humerus,
     L0_mm: 179, F0_N: 1142.6, pennation_deg: 22, P1_mm: [35, 25, 35], P2_mm: [136, -12, 10]}
  - {number: 3, name: deltoid_middle, label: "Deltoid - Middle Fascicles", origin: trunk, insertion: humerus,
     L0_mm: 159, F0_N: 1142.6, pennation_deg: 15, P1_mm: [35, -22, 20], P2_mm: [136, -24, 18]}
  - {number: 4, name: deltoid_posterior, label: "Deltoid - Posterior Fascicles", origin: trunk, insertion: humerus,
     L0_mm: 148, F0_N: 259.9, pennation_deg: 18, P1_mm: [-35, 10, 0], P2_mm: [136, -24, 18]}
  - {number: 5, name: latissimus_dorsi, label: "Latissimus Dorsi", origin: trunk, insertion: humerus,
     L0_mm: 380, F0_N: 1059.2, pennation_deg: 21, P1_mm: [-65, 110, -290], P2_mm: [75, 25, 9]}
  - {number: 6, name: pectoralis_major, label: "Pectoralis Major", origin: trunk, insertion: humerus,
     L0_mm: 147, F0_N: 1270.3, pennation_deg: 22, P1_mm: [45, 110, 10], P2_mm: [36, 0, 25]}
  - {number: 7, name: supraspinatus, label: "Supraspinatus", origin: trunk, insertion: humerus,
     L0_mm: 108, F0_N: 487.8, pennation_deg: 7, P1_mm: [-36, 80, 35], P2_mm: [-32, 2, -13]}
  - {number: 8, name: infraspinatus, label: "Infraspinatus", origin: trunk, insertion: humerus,
     L0_mm: 111, F0_N: 1210.8, pennation_deg: 19, P1_mm: [-32, 80, -40], P2_mm: [-26, 0, -20]}
  - {number: 9, name: biceps_long, label: "Biceps brachii caput longus", origin: trunk, insertion: radius,
     L0_mm: 388, F0_N: 624.3, pennation_deg: 0, P1_mm: [0, -15, 10], P2_mm: [34, 16, 0]}
  - {number: 10, name: biceps_short, label: "Biceps brachii caput brevis", origin: trunk, insertion: radius,
     L0_mm: 324, F0_N: 435.6, pennation_deg: 0, P1_mm: [20, 30, 25], P2_mm: [3, 16, 0]}
  - {number: 11, name: triceps_long, label: "Triceps brachii caput longus", origin: trunk, insertion: ulna,
     L0_mm: 290, F0_N: 798.5, pennation_deg: 12, P1_mm: [-35, 20, -20], P2_mm: [-15, 0, -22]}
  - {number: 12, name: anconeus, label: "Anconeus", origin: humerus, insertion: ulna,
     L0_mm: 55, F0_N: 350, pennation_deg: 0, P1_mm: [300, -5, -12], P2_mm: [-14, 7, -11]}
  - {number: 13, name: triceps_lateral_medial, label: "Triceps brachii caput laterale/mediale", origin: humerus, insertion: ulna,
     L0_mm: 211, F0_N: 1248.6, pennation_deg: 9, P1_mm: [112, 0, -28], P2_mm: [-27, 0, -6]}
  - {number: 14, name: brachialis, label: "Brachialis", origin: humerus, insertion: ulna,
     L0_mm: 140, F0_N: 987.3, pennation_deg: 0, P1_mm: [196, -8, 16], P2_mm: [17, 15, 5]}
  - {number: 15, name: brachioradialis, label: "Brachioradialis", origin: humerus, insertion: radius,
     L0_mm: 306, F0_N: 261.3, pennation_deg: 2.4, pennation_note: "2.4 +- 6",
     P1_mm: [246, -7, 0], P2_mm: [238, -18, 13]}
  - {number: 16, name: pronator_teres, label: "Pronator teres", origin: humerus, insertion: radius,
     L0_mm: 148, F0_N: 566.2, pennation_deg: 9.6, pennation_note: "9.6 +- 8",
     P1_mm: [270, 33, -7], P2_mm: [55, -18, 12]}
  - {number: 17, name: flexor_carpi_ulnaris, label: "Flexor carpi ulnaris", origin: humerus, insertion: hand,
     L0_mm: 317, F0_N: 128.9, pennation_deg: 12.1, P1_mm: [265, 27, -5], P2_mm: [5, 30, 23]}
  - {number: 18, name: extensor_carpi_ulnaris, label: "Extensor carpi ulnaris", origin: humerus, insertion: hand,
     L0_mm: 290, F0_N: 93.2, pennation_deg: 3.5, P1_mm: [269, -27, -5], P2_mm: [5, 30, -18]}
  - {number: 19, name: extensor_digitorum, label: "Extensor digitorum", origin: humerus, insertion: hand,
     L0_mm: 387, F0_N: 100.7, pennation_deg: 3.0, P1_mm: [269, -20, -20], P2_mm: [8, 0, -16]}
  - {number: 20, name: flexor_digitorum_superficialis, label: "Flexor digitorum superficialis", origin: humerus, insertion: hand,
     L0_mm: 380, F0_N: 226.6, pennation_deg: 4.9, pennation_note: "4.9 +- 0.7",
     P1_mm: [275, 27, -10], P2_mm: [7, 18, 26]}
  - {number: 21, name: flexor_carpi_radialis, label: "Flexor carpi radialis", origin: humerus, insertion: hand,
     L0_mm: 307, F0_N: 74, pennation_deg: 3.1, P1_mm: [275, 27, -7], P2_mm: [3, -20, 32]}
  - {number: 22, name: extensor_carpi_radialis, label: "Extensor carpi radialis", origin: humerus, insertion: hand,
     L0_mm: 305, F0_N: 405.4, pennation_deg: 0, P1_mm: [245, -20, 0], P2_mm: [5, -23, -11]}
  - {number: 23, name: pronator_quadratus, label: "Pronator quadratus", origin: ulna, insertion: radius,
     L0_mm: 33, F0_N: 75.5, pennation_deg: 9.9, pennation_note: "9.9 +- 3",
     P1_mm: [200, 7, 14], P2_mm: [236, 27, 23]}
  - {number: 24, name: supinator, label: "Supinator", origin: ulna, insertion: radius,
     L0_mm: 61, F0_N: 476, pennation_deg: 15, pennation_note: "< 15",
     P1_mm: [13, 17, -8], P2_mm: [28, 13, -24]}
  - {number: 25, name: abductor_pollicis_longus, label: "Abductor pollicis longus", origin: ulna, insertion: hand,
     L0_mm: 202, F0_N: 59.5, pennation_deg: 2.6, pennation_note: "2.6 +- 6",
     P1_mm: [115, -21, -5], P2_mm: [3, -18, 23]}
