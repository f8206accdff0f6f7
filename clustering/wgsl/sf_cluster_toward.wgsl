// requires: sf_cluster_fetch
// From x to cluster k: vec4(unit direction, r^2 / r'^2), or zero when the cluster is at
// x (r: its distance from the reference point, r': from x).
fn sf_cluster_toward(clusters: texture_2d<f32>, side: i32, k: i32, x: vec3<f32>) -> vec4<f32> {
    let q1 = sf_cluster_fetch(clusters, side, k, 1);
    let towards = q1.xyz - x;
    let d2 = dot(towards, towards);
    if (d2 < 1e-18) {
        return vec4<f32>(0.0);
    }
    return vec4<f32>(towards * inverseSqrt(d2), q1.w * q1.w / d2);
}
