"""Experiments over the engine: pose grids, dispatch to servers, the paper's presets and figures."""
