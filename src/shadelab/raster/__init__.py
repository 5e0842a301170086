"""Rasterization: fixed-point edge functions, scanline spans, binning into row bands, visibility per band."""
