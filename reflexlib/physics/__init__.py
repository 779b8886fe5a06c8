"""The walker and one trial: muscles, the model, the 56 parameters (and their CSV format), the
reflex controller, the energy, the per-step trace, the compiled closed loop, the evaluation
trial, the physics fingerprint and the trial benchmark. Nothing here knows of searches,
modulators or studies."""
