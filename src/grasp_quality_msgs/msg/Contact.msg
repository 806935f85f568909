# One contact patch between a hand link and the object (Miller & Allen 1999, section 3.3.1),
# decomposed after Nguyen into point contacts at the patch vertices.
# Frame: the object frame (header.frame_id of the enclosing GraspQuality). Units: SI (metres).

uint8 POINT=0   # the patch is a single point: one vertex
uint8 LINE=1    # the patch is a segment: two vertices, its endpoints
uint8 PLANE=2   # the patch is a polygon: three or more vertices, its corners

string link                       # URDF name of the hand link in contact, e.g. "palm", "f1_distal"
uint8 type                        # POINT, LINE or PLANE
geometry_msgs/Point[] vertices    # patch corners, metres, object frame; one friction pyramid each
geometry_msgs/Point position      # representative position: the centroid of the vertices, metres
geometry_msgs/Vector3 normal      # unit contact normal, pointing into the object
float64 friction                  # Coulomb static friction coefficient mu of the material pair
uint32 edges_per_vertex           # m, sides of the friction pyramid (1 when friction is 0)
# Friction-pyramid edge forces f_j = n + mu (cos(2 pi j/m) t1 + sin(2 pi j/m) t2), vertex-major:
# entry v * edges_per_vertex + j is edge j at vertex v. Unit normal component (per unit normal force).
geometry_msgs/Vector3[] cone_edges
