// requires: sf_cluster_fetch
// Thesis III, classical (non-localized): cluster k in its direction from the reference
// point `origin`, with its own solid angle. Returns vec4(direction, solid angle).
fn sf_cluster_classical(clusters: texture_2d<f32>, side: i32, k: i32, x: vec3<f32>,
                        origin: vec3<f32>) -> vec4<f32> {
    let q0 = sf_cluster_fetch(clusters, side, k, 0);
    let towards = sf_cluster_fetch(clusters, side, k, 1).xyz - origin;
    let r = length(towards);
    return vec4<f32>(select(vec3<f32>(0.0), towards / r, r > 0.0), q0.w);
}
