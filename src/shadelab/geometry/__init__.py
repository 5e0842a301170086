"""Vertex stage: model/view/projection transforms, near/far (and guard-band) clipping, screen vertices."""
