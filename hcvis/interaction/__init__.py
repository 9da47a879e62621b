"""What a person does with the mouse and keys: drawing polygons, dragging handles, picking at any zoom, one-line messages (pyvista widgets, no Qt)."""
