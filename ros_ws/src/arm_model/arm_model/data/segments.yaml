# Segment anthropometry of the four presets.
#
# Units as printed in the thesis: length mm, mass kg, inertia kg mm^2 (principal moments about
# the centre of mass, in the body frame: x along the bone, y medial, z superior).
# The loader converts to SI once (m, kg, kg m^2).
#
# Sources (thesis = ../../../../../../shared/seed/000_1a2c15d0f77642d0.txt, English part):
#   thesis_reference  Table 3 (masses, inertias; 50th percentile male, 180 cm, 80 kg)
#                     Table 4 (reference lengths 300 / 250 / 100 mm)
#   collective_pilot  Table 14 (170 cm, 70 kg, "mesomorph")
#   ectomorph         Table 15, Pilot A (160 cm, 60 kg; the table header repeats 170/70, the
#                     text of section 4.3.5 gives 160/60)
#   endomorph         Table 15, Pilot B (190 cm, 90 kg; same remark, text gives 190/90)
# Radius and ulna share one forearm length in every table.
presets:
  thesis_reference:
    source: "Thesis Table 3 (inertial properties) and Table 4 (lengths)"
    description: "50th percentile male of the thesis' model validation"
    stature_cm: 180
    body_mass_kg: 80
    segments:
      humerus: {length_mm: 300, mass_kg: 2.09, inertia_kgmm2: [3119, 18325, 15763.2]}
      radius:  {length_mm: 250, mass_kg: 0.66, inertia_kgmm2: [480, 3568, 3409]}
      ulna:    {length_mm: 250, mass_kg: 0.87, inertia_kgmm2: [300, 5352, 5133]}
      hand:    {length_mm: 100, mass_kg: 0.53, inertia_kgmm2: [807, 3949, 4262]}
  collective_pilot:
    source: "Thesis Table 14"
    description: "170 cm, 70 kg collective pilot (mesomorph) of the Liverpool simulations"
    stature_cm: 170
    body_mass_kg: 70
    segments:
      humerus: {length_mm: 297, mass_kg: 2.02, inertia_kgmm2: [2555.2, 14411.2, 16228.9]}
      radius:  {length_mm: 261, mass_kg: 0.61, inertia_kgmm2: [388.2, 2662, 2717]}
      ulna:    {length_mm: 261, mass_kg: 0.59, inertia_kgmm2: [582.2, 3994, 4076]}
      hand:    {length_mm: 68, mass_kg: 0.43, inertia_kgmm2: [195.4, 724, 724]}
  ectomorph:
    source: "Thesis Table 15, Pilot A (stature and mass from section 4.3.5)"
    description: "160 cm, 60 kg pilot with a smaller frame than average"
    stature_cm: 160
    body_mass_kg: 60
    segments:
      humerus: {length_mm: 278, mass_kg: 1.81, inertia_kgmm2: [1984, 13059, 14133]}
      radius:  {length_mm: 244, mass_kg: 0.56, inertia_kgmm2: [296, 2372, 2454]}
      ulna:    {length_mm: 244, mass_kg: 0.71, inertia_kgmm2: [444, 3557, 3680]}
      hand:    {length_mm: 66, mass_kg: 0.38, inertia_kgmm2: [167.4, 508, 642]}
  endomorph:
    source: "Thesis Table 15, Pilot B (stature and mass from section 4.3.5)"
    description: "190 cm, 90 kg pilot with a larger frame than average"
    stature_cm: 190
    body_mass_kg: 90
    segments:
      humerus: {length_mm: 334, mass_kg: 2.47, inertia_kgmm2: [3686, 17112, 20420]}
      radius:  {length_mm: 293, mass_kg: 0.72, inertia_kgmm2: [572, 3244, 3244]}
      ulna:    {length_mm: 293, mass_kg: 0.95, inertia_kgmm2: [858, 4866, 4866]}
      hand:    {length_mm: 73, mass_kg: 0.53, inertia_kgmm2: [251, 808, 890]}
