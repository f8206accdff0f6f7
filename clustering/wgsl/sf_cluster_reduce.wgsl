// requires: sf_cluster_texel_solid_angle
// Thesis III's clustering, one output texel of the (3M, 6M) cluster texture: the sums
// over the (size/side)^2 texels of cluster (face, row, column) of the cube map stored
// as three (size, 6 size) textures, face f in columns f*size... (radiance with a = 1
// where the texel sees something; world point; unit normal). Quantity 0: (mean
// radiance, solid angle); 1: (mean point, its distance from origin); 2: (vector area
// towards origin, 0). Each texel weighs its solid angle; its area is
// solid angle * distance^2 / max(|cos|, 1e-3).
fn sf_cluster_reduce(radiance: texture_2d<f32>, position: texture_2d<f32>,
                     normal: texture_2d<f32>, size: i32, side: i32, origin: vec3<f32>,
                     p: vec2<i32>) -> vec4<f32> {
    let face = p.x / side;
    let column = p.x - face * side;
    let quantity = p.y / side;
    let row = p.y - quantity * side;
    let block = size / side;
    var solid = 0.0;
    var sum_radiance = vec3<f32>(0.0);
    var sum_point = vec3<f32>(0.0);
    var area = vec3<f32>(0.0);
    for (var i: i32 = 0; i < block; i++) {
        for (var j: i32 = 0; j < block; j++) {
            let r = row * block + i;
            let c = column * block + j;
            let texel = vec2<i32>(face * size + c, r);
            let l = textureLoad(radiance, texel, 0);
            if (l.a < 0.5) {
                continue;
            }
            let at = textureLoad(position, texel, 0).xyz;
            let n = textureLoad(normal, texel, 0).xyz;
            let w = sf_cluster_texel_solid_angle(r, c, size);
            let offset = at - origin;
            let d2 = dot(offset, offset);
            let cosine = dot(n, offset) * inverseSqrt(max(d2, 1e-30));
            let a = w * d2 / max(abs(cosine), 1e-3);
            solid += w;
            sum_radiance += w * l.rgb;
            sum_point += w * at;
            area += select(a, -a, cosine > 0.0) * n;
        }
    }
    let safe = select(1.0, solid, solid > 0.0);
    let mean_point = select(origin, sum_point / safe, solid > 0.0);
    if (quantity == 0) {
        return vec4<f32>(sum_radiance / safe, solid);
    }
    if (quantity == 1) {
        return vec4<f32>(mean_point, length(mean_point - origin));
    }
    return vec4<f32>(area, 0.0);
}
