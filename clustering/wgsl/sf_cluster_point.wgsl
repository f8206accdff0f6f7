// requires: sf_cluster_fetch, sf_cluster_toward
// Thesis III, point to point: solid angle * r^2 / r'^2, bounded by 2 pi.
// Returns vec4(direction from x, solid angle from x).
fn sf_cluster_point(clusters: texture_2d<f32>, side: i32, k: i32, x: vec3<f32>,
                    origin: vec3<f32>) -> vec4<f32> {
    let t = sf_cluster_toward(clusters, side, k, x);
    let omega = sf_cluster_fetch(clusters, side, k, 0).w;
    return vec4<f32>(t.xyz, min(omega * t.w, 6.28318530717958648));
}
