"""The kinematic flow closure: the material flux field of Nedderman's modified kinematic model
through the channel the stagnant-zone model opens (`velocity`), its time loop as one numba kernel
(`kernel`), and the orchestrator that runs a scene's discharge with it (`discharge`)."""
