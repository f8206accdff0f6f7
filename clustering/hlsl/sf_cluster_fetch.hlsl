// Quantity q (0: radiance, solid angle; 1: point, distance; 2: vector area) of cluster
// k of the (3M, 6M) cluster texture, M = side.
float4 sf_cluster_fetch(Texture2D<float4> clusters, int side, int k, int q) {
    int per_face = side * side;
    int face = k / per_face;
    int rest = k - face * per_face;
    int row = rest / side;
    int column = rest - row * side;
    return clusters.Load(int3(face * side + column, q * side + row, 0));
}
