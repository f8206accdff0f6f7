// requires: sf_cluster_fetch, sf_cluster_toward
// Orientation-corrected point to point (not in the thesis): solid angle * r^2/r'^2 *
// cos(theta')/cos(theta), the cluster's normal against the directions to x and to the
// reference point; bounded by 2 pi, zero when the cluster faces away from x.
fn sf_cluster_oriented(clusters: texture_2d<f32>, side: i32, k: i32, x: vec3<f32>,
                       origin: vec3<f32>) -> vec4<f32> {
    let t = sf_cluster_toward(clusters, side, k, x);
    let q0 = sf_cluster_fetch(clusters, side, k, 0);
    let p = sf_cluster_fetch(clusters, side, k, 1).xyz;
    let a = sf_cluster_fetch(clusters, side, k, 2).xyz;
    let la = length(a);
    let facing = select(vec3<f32>(0.0), a / la, la > 0.0);
    let to_origin = origin - p;
    let cos_o = dot(facing, to_origin) / max(length(to_origin), 1e-9);
    let cos_x = max(-dot(facing, t.xyz), 0.0);
    let omega = q0.w * t.w * cos_x / max(cos_o, 1e-3);
    return vec4<f32>(t.xyz, min(omega, 6.28318530717958648));
}
