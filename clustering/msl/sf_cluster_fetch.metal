// Quantity q (0: radiance, solid angle; 1: point, distance; 2: vector area) of cluster
// k of the (3M, 6M) cluster texture, M = side.
float4 sf_cluster_fetch(texture2d<float> clusters, int side, int k, int q) {
    int per_face = side * side;
    int face = k / per_face;
    int rest = k - face * per_face;
    int row = rest / side;
    int column = rest - row * side;
    return clusters.read(uint2(face * side + column, q * side + row), 0);
}
