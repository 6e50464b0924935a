"""Documentation tooling: the HTML site and the computed numbers in the Markdown docs."""
