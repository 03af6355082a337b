"""Reading episode logs back: replay, run identities, rescoring, audit, export, plots, reports,
calibration."""
