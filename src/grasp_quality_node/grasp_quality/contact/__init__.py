"""Contact: collision queries, closing the fingers, contact patches and regions, friction
cones."""
