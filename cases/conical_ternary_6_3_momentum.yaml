# The paper's own flow model for scene conical_ternary_6_3: every key of cases/conical_ternary_6_3.yaml, with the velocity
# field from the bulk momentum equation and the pseudo-viscosity (paper eq 2, sections 2.2-2.3)
# instead of the kinematic field. The paper's step cap (1e-3 s, Table 1) is the default.
name: conical_ternary_6_3_momentum
base: conical_ternary_6_3
description: >
  Scene conical_ternary_6_3 with the momentum closure (the paper's PHYSICA model): the velocity field, the free
  surface and the discharge follow from the momentum equation; compare with conical_ternary_6_3.
physics:
  flow_closure: momentum
