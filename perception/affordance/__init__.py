"""Where2Act-style pull affordance: simulated pull interactions, their labels, and a per-pixel U-Net."""
