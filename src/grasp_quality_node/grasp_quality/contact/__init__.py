"""Contact: collision queries, closing the fingers, mesh features, contact patches and their
friction cones."""
