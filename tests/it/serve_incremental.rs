//! The daemon's incremental analysis (the `GiaProcessor` it runs per frame, keeping its state
//! across the frames of a mesh generation) gives the same intersecting pairs and path kinds as a
//! full analysis from scratch, on every frame of a recorded mock stream that tangles.

use untangle::gia::analyze_with_topology;
use untangle::mesh::{Mesh, Topology};
use untangle::mock::{build_scene, read_recording, Record, Recorder};
use untangle::serve::{FrameProcessor, GiaProcessor};

#[test]
fn incremental_frames_equal_full_analyses_on_a_recorded_stream() {
    // Record a tangling stream of the mock simulator (no daemon needed to produce it).
    let path = std::env::temp_dir().join(format!("untangle-incr-{}.bin", std::process::id()));
    let mut scene = build_scene("drape", 14).unwrap();
    let mut rec = Recorder::create(&path, "drape").unwrap();
    rec.write(&Record::Mesh {
        triangles: scene.triangles.clone(),
        uvs: scene.uvs.clone(),
        mass: 0.0,
        dt: 0.0,
        thickness: 0.0,
        self_contact: untangle_proto::self_contact::SIMULATOR,
    })
    .unwrap();
    for frame in 0..120 {
        rec.write(&Record::Frame {
            frame,
            positions: scene.cloth.positions.clone(),
        })
        .unwrap();
        scene.cloth.step(None);
    }
    rec.finish().unwrap();

    let (_, records) = read_recording(&path).unwrap();
    let _ = std::fs::remove_file(&path);
    let mut mesh = Mesh::default();
    let mut topo = Topology::default();
    let mut processor = GiaProcessor::default();
    let (mut frames, mut tangled) = (0, 0);
    for r in &records {
        match r {
            Record::Mesh { triangles, uvs, .. } => {
                mesh.triangles = triangles.clone();
                mesh.tri_uvs = triangles.clone();
                mesh.uvs = uvs.iter().map(|u| [u[0] as f64, u[1] as f64]).collect();
                mesh.positions = vec![[0.0; 3]; uvs.len()];
                topo = Topology::build(&mesh).unwrap();
                processor.set_mesh(&mesh, &topo);
            }
            Record::Frame { frame, positions } => {
                // The processor loads the frame as it lies on the wire (f32) into its mesh; the
                // full analysis gets the same positions widened.
                let flat: Vec<f32> = positions.iter().flatten().copied().collect();
                let mut widened = mesh.clone();
                for (p, q) in widened.positions.iter_mut().zip(positions) {
                    *p = [q[0] as f64, q[1] as f64, q[2] as f64];
                }
                let full = analyze_with_topology(&widened, &topo).unwrap();
                let out = processor.process(&flat, &mut mesh, &topo).unwrap();
                assert_eq!(mesh.positions, widened.positions, "frame {frame}: loaded");
                assert_eq!(
                    out.intersecting_pairs as usize,
                    full.intersecting_pairs.len(),
                    "frame {frame}: intersecting pairs"
                );
                assert_eq!(
                    out.segments as usize,
                    full.segments.len(),
                    "frame {frame}: segments"
                );
                let kinds: Vec<u32> = full.kind_counts().iter().map(|&k| k as u32).collect();
                assert_eq!(
                    out.path_counts.to_vec(),
                    kinds,
                    "frame {frame}: paths by kind"
                );
                frames += 1;
                tangled += usize::from(!full.intersecting_pairs.is_empty());
            }
            Record::Header { .. } => {}
        }
    }
    assert_eq!(frames, 120);
    assert!(
        tangled > 10,
        "the stream must tangle to test anything ({tangled} tangled frames)"
    );
}
