"""The lighting function of SCENE.md (Blinn-Phong) over rows of a G-buffer, shared by every method."""
