"""The training hyperparameter files, installed as coopenv._configs (see coopenv.lab.configs)."""
