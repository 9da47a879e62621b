"""The Qt window: the main window, its parts, actions, dialogs, the compute worker and the comparison window (PyQt6, pyvistaqt)."""
