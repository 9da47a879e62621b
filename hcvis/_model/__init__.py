"""What the model keeps beside itself: callbacks by event name, undo/redo steps, and what a scene file keeps of a model (no Qt, no plotting)."""
