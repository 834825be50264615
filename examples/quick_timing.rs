use untangle::gia::Analyzer;
use untangle::mesh::{Mesh, Topology};
fn grid(mesh: &mut Mesh, n: usize, size: f64, offset: [f64; 2], z: impl Fn(f64, f64) -> f64) {
    let base = mesh.positions.len() as u32;
    let ubase = mesh.uvs.len() as u32;
    for j in 0..n {
        for i in 0..n {
            let (u, v) = (i as f64 / (n - 1) as f64, j as f64 / (n - 1) as f64);
            let (x, y) = (offset[0] + u * size, offset[1] + v * size);
            mesh.positions.push([x, y, z(x, y)]);
            mesh.uvs.push([u, v]);
        }
    }
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let a = (j * n + i) as u32;
            let (b, c, d) = (a + 1, a + n as u32, a + n as u32 + 1);
            for t in [[a, b, d], [a, d, c]] {
                mesh.triangles.push([base + t[0], base + t[1], base + t[2]]);
                mesh.tri_uvs
                    .push([ubase + t[0], ubase + t[1], ubase + t[2]]);
            }
        }
    }
}
fn main() {
    let flat = std::env::args().nth(1).is_some();
    let mut m = Mesh::default();
    grid(&mut m, 159, 4.0, [0.0, 0.0], |x, y| {
        if flat {
            0.0
        } else {
            0.01 * (x * 3.0).sin() * (y * 2.0).cos()
        }
    });
    grid(&mut m, 159, 4.0, [0.013, 0.007], |x, y| {
        let mut z = 0.3;
        for (cx, cy) in [(1.0, 1.0), (3.0, 1.0), (2.0, 2.0), (1.0, 3.0), (3.0, 3.0)] {
            let r2 = (x - cx as f64).powi(2) + (y - cy as f64).powi(2);
            z -= 0.6 * (-r2 * 8.0).exp();
        }
        z
    });
    let topo = Topology::build(&m).unwrap();
    println!("triangles {}", m.triangle_count());
    let mut an = Analyzer::default();
    let mut tot = vec![];
    for i in 0..15 {
        let a = an.run(&m, &topo).unwrap();
        if i == 0 {
            println!(
                "pairs {} segs {} paths {}",
                a.intersecting_pairs.len(),
                a.segments.len(),
                a.paths.len()
            );
        }
        println!("{:?}", a.timings);
        tot.push(a.timings.total);
    }
    tot.sort_by(|a, b| a.partial_cmp(b).unwrap());
    println!("median total {:.2} ms", tot[tot.len() / 2]);
}
