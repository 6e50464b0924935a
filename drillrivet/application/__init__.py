"""The application layer: the public API, posture adjustment, the Drake cross-check, workspaces."""
