"""Studies over the deflection-model registry: workspace maps and global indices (Figs. 9-12, Eq. 33),
compensation, sensitivity, uncertainty, parameter sweeps, and their plots."""
