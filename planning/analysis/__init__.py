"""Measurements of episodes that are not part of any solver: uncertainty traces for plots and reports."""
