"""Reports: tables and text forms, notebook helpers, figures, the notebook runner."""
