# The paper's own flow model for scene flat_binary_6_2: every key of cases/flat_binary_6_2.yaml, with the velocity
# field from the bulk momentum equation and the pseudo-viscosity (paper eq 2, sections 2.2-2.3)
# instead of the kinematic field. The paper's step cap (1e-3 s, Table 1) is the default.
name: flat_binary_6_2_momentum
base: flat_binary_6_2
description: >
  Scene flat_binary_6_2 with the momentum closure (the paper's PHYSICA model): the velocity field, the free
  surface and the discharge follow from the momentum equation; compare with flat_binary_6_2.
physics:
  flow_closure: momentum
