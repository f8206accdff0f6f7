// Quantity q (0: radiance, solid angle; 1: point, distance; 2: vector area) of cluster
// k of the (3M, 6M) cluster texture, M = side.
fn sf_cluster_fetch(clusters: texture_2d<f32>, side: i32, k: i32, q: i32) -> vec4<f32> {
    let per_face = side * side;
    let face = k / per_face;
    let rest = k - face * per_face;
    let row = rest / side;
    let column = rest - row * side;
    return textureLoad(clusters, vec2<i32>(face * side + column, q * side + row), 0);
}
