"""Input and output at the edges of the continuum stage: scene files (`case`) and their schema
(`schema`), result files (`results`), the outlet record (`outlet`) and table (`outlet_table`),
ParaView field export (`field_export`), figures (`figures`) and the cost a run announces
before it starts (`run_estimate`)."""
