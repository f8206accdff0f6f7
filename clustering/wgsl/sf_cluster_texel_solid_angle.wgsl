// requires: sf_cluster_corner
// Exact solid angle of texel (row, column) of a face of `size` texels a side, seen
// from the cube's centre (the same on every face).
fn sf_cluster_texel_solid_angle(row: i32, column: i32, size: i32) -> f32 {
    let scale = 2.0 / f32(size);
    let x0 = f32(column) * scale - 1.0;
    let y0 = f32(row) * scale - 1.0;
    let x1 = x0 + scale;
    let y1 = y0 + scale;
    return sf_cluster_corner(x1, y1) - sf_cluster_corner(x0, y1)
         - sf_cluster_corner(x1, y0) + sf_cluster_corner(x0, y0);
}
