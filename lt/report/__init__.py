"""The report stage: comparison tables, figures and the HTML/PDF report."""
