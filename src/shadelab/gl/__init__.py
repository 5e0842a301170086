"""OpenGL cross-check backend (moderngl, headless EGL / Mesa llvmpipe). moderngl is imported lazily.

    from shadelab.gl import available, render_gl, GLRenderer, agreement
    ok, why = available()
    frame = render_gl(scene, "phong")
"""
from .backend import GL_METHODS, MAX_LIGHTS, GLRenderer, agreement, available, render_gl

__all__ = ["GL_METHODS", "MAX_LIGHTS", "GLRenderer", "agreement", "available", "render_gl"]
