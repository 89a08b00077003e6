"""What every stage shares: parameter tables, provenance and manifests, the stage scripts' frame,
compiled CasADi functions, figures and the paper comparisons."""
