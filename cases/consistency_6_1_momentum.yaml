# The paper's own flow model for scene consistency_6_1: every key of cases/consistency_6_1.yaml, with the velocity
# field from the bulk momentum equation and the pseudo-viscosity (paper eq 2, sections 2.2-2.3)
# instead of the kinematic field. The paper's step cap (1e-3 s, Table 1) is the default.
name: consistency_6_1_momentum
base: consistency_6_1
description: >
  Scene consistency_6_1 with the momentum closure (the paper's PHYSICA model): the velocity field, the free
  surface and the discharge follow from the momentum equation; compare with consistency_6_1.
physics:
  flow_closure: momentum
