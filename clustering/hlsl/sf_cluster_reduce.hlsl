// requires: sf_cluster_texel_solid_angle
// Thesis III's clustering, one output texel of the (3M, 6M) cluster texture: the sums
// over the (size/side)^2 texels of cluster (face, row, column) of the cube map stored
// as three (size, 6 size) textures, face f in columns f*size... (radiance with a = 1
// where the texel sees something; world point; unit normal). Quantity 0: (mean
// radiance, solid angle); 1: (mean point, its distance from origin); 2: (vector area
// towards origin, 0). Each texel weighs its solid angle; its area is
// solid angle * distance^2 / max(|cos|, 1e-3).
float4 sf_cluster_reduce(Texture2D<float4> radiance, Texture2D<float4> position,
                         Texture2D<float4> normal, int size, int side, float3 origin, int2 p) {
    int face = p.x / side;
    int column = p.x - face * side;
    int quantity = p.y / side;
    int row = p.y - quantity * side;
    int block = size / side;
    float solid = 0.0;
    float3 sum_radiance = (float3)0.0;
    float3 sum_point = (float3)0.0;
    float3 area = (float3)0.0;
    for (int i = 0; i < block; ++i) {
        for (int j = 0; j < block; ++j) {
            int r = row * block + i;
            int c = column * block + j;
            int3 texel = int3(face * size + c, r, 0);
            float4 l = radiance.Load(texel);
            if (l.a < 0.5) {
                continue;
            }
            float3 at = position.Load(texel).xyz;
            float3 n = normal.Load(texel).xyz;
            float w = sf_cluster_texel_solid_angle(r, c, size);
            float3 offset = at - origin;
            float d2 = dot(offset, offset);
            float cosine = dot(n, offset) * rsqrt(max(d2, 1e-30));
            float a = w * d2 / max(abs(cosine), 1e-3);
            solid += w;
            sum_radiance += w * l.rgb;
            sum_point += w * at;
            area += (cosine > 0.0 ? -a : a) * n;
        }
    }
    float safe = solid > 0.0 ? solid : 1.0;
    float3 mean_point = solid > 0.0 ? sum_point / safe : origin;
    if (quantity == 0) {
        return float4(sum_radiance / safe, solid);
    }
    if (quantity == 1) {
        return float4(mean_point, length(mean_point - origin));
    }
    return float4(area, 0.0);
}
