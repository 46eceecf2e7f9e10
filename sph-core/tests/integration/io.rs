//! Particle output read back by independent readers: the VTK files by the vtkio crate, the CSV
//! files by the csv crate, the .pvd series by a plain scan of its `DataSet` entries.
//!
//! Every value is compared bit for bit: the VTK files hold big-endian f64 and the CSV files
//! Rust's shortest round-trip decimal form, so no tolerance is needed.

use sph_core::glam::{DVec2, DVec3};
use sph_core::io::{FrameSeries, OutputError, write_atomically, write_csv, write_vtk};
use sph_core::{Kind, Particles, PermuteScratch, Vector};
use std::fs;
use std::path::Path;
use vtkio::model::{
    Attribute, CellType, DataSet, ElementType, IOBuffer, UnstructuredGridPiece, VertexNumbers,
};

/// Five particles of both kinds with values that neither f32 nor a short decimal can hold,
/// including negative, huge and tiny ones, so that a swapped, truncated or narrowed field shows;
/// re-sorted after creation, so that their ids are not their indices.
fn sample<V: Vector>() -> Particles<V> {
    let mut particles = Particles::new();
    for i in 0..5 {
        let x = i as f64;
        let kind = if i % 2 == 0 { Kind::Fluid } else { Kind::Wall };
        let position = V::from_fn(|axis| 0.1 * x + (axis as f64 + 1.0) / 3.0 - 1e-9);
        let velocity = V::from_fn(|axis| -(x + 1.0) * std::f64::consts::PI.powi(axis as i32 + 1));
        particles.push(kind, position, velocity, 0.01 + x / 7.0, 1000.0);
        particles.density[i] = 1000.0 + 12.345 * x.sqrt();
        particles.pressure[i] = (x - 2.5) * 1e5 / 3.0;
    }
    particles.mass[4] = 1e-300;
    particles.pressure[3] = -1.5e300;
    particles.permute(&[3, 0, 4, 1, 2], &mut PermuteScratch::default());
    assert_eq!(
        particles.id,
        [3, 0, 4, 1, 2],
        "control: ids are not indices"
    );
    particles
}

/// The sample moved by `shift` in every component, for frames that differ.
fn shifted<V: Vector>(particles: &Particles<V>, shift: f64) -> Particles<V> {
    let mut moved = particles.clone();
    for x in &mut moved.position {
        *x += V::splat(shift);
    }
    moved
}

fn assert_bits_eq(what: &str, got: &[f64], want: &[f64]) {
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert!(
        bits(got) == bits(want),
        "{what}: read {got:?}, wrote {want:?} (tolerance: none, f64 must round-trip bit-exactly)"
    );
}

fn embedded<V: Vector>(vectors: &[V]) -> Vec<f64> {
    vectors.iter().flat_map(|v| v.embed3().to_array()).collect()
}

pub(super) fn read_vtk(path: &Path) -> UnstructuredGridPiece {
    let vtk = vtkio::Vtk::import(path).unwrap_or_else(|e| panic!("vtkio reads {path:?}: {e}"));
    let DataSet::UnstructuredGrid { pieces, .. } = vtk.data else {
        panic!("{path:?} is not an unstructured grid: {:?}", vtk.data);
    };
    assert_eq!(pieces.len(), 1, "pieces in {path:?}");
    let piece = pieces.into_iter().next().unwrap();
    piece.into_loaded_piece_data(None).unwrap()
}

fn f64s(buffer: &IOBuffer, what: &str) -> Vec<f64> {
    match buffer {
        IOBuffer::F64(values) => values.clone(),
        other => panic!("{what} is not f64 (double): {other:?}"),
    }
}

/// Checks everything vtkio reads from `path` against `particles`.
fn assert_vtk_holds<V: Vector>(path: &Path, particles: &Particles<V>) {
    let header = fs::read(path).unwrap();
    assert!(
        header.starts_with(b"# vtk DataFile Version 3.0\nsph-lab particles\nBINARY\n"),
        "legacy binary header"
    );
    let piece = read_vtk(path);
    let n = particles.len();
    assert_bits_eq(
        "points",
        &f64s(&piece.points, "points"),
        &embedded(&particles.position),
    );
    let VertexNumbers::Legacy {
        num_cells,
        vertices,
    } = &piece.cells.cell_verts
    else {
        panic!("legacy cell list expected: {:?}", piece.cells.cell_verts);
    };
    assert_eq!(*num_cells as usize, n, "one cell per particle");
    let one_vertex_each: Vec<u32> = (0..n as u32).flat_map(|i| [1, i]).collect();
    assert_eq!(vertices, &one_vertex_each, "cell i is vertex i");
    assert_eq!(piece.cells.types, vec![CellType::Vertex; n], "cell types");

    let fields: Vec<_> = piece.data.point.iter().map(data_array).collect();
    let names: Vec<&str> = fields.iter().map(|(name, _, _)| *name).collect();
    assert_eq!(
        names,
        ["velocity", "density", "pressure", "mass", "kind", "id"]
    );
    let (_, elem, velocity) = fields[0];
    assert_eq!(*elem, ElementType::Vectors, "velocity is a VECTORS field");
    assert_bits_eq(
        "velocity",
        &f64s(velocity, "velocity"),
        &embedded(&particles.velocity),
    );
    let scalars = [&particles.density, &particles.pressure, &particles.mass];
    for (&(name, elem, data), want) in fields[1..4].iter().zip(scalars) {
        assert!(
            matches!(elem, ElementType::Scalars { num_comp: 1, .. }),
            "{name}: {elem:?}"
        );
        assert_bits_eq(name, &f64s(data, name), want);
    }
    let kinds: Vec<i32> = particles
        .kind
        .iter()
        .map(|&k| (k == Kind::Wall).into())
        .collect();
    assert_eq!(fields[4].2, &IOBuffer::I32(kinds), "kind: 0 fluid, 1 wall");
    assert!(
        matches!(fields[5].1, ElementType::Scalars { num_comp: 1, .. }),
        "id: {:?}",
        fields[5].1
    );
    assert_eq!(
        fields[5].2,
        &IOBuffer::U32(particles.id.clone()),
        "id: the stable ids, as unsigned_int"
    );
}

pub(super) fn data_array(attribute: &Attribute) -> (&str, &ElementType, &IOBuffer) {
    match attribute {
        Attribute::DataArray(array) => (&array.name, &array.elem, &array.data),
        Attribute::Field { name, .. } => panic!("unexpected FIELD {name}"),
    }
}

fn vtk_round_trip<V: Vector>() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("state.vtk");
    let particles = sample::<V>();
    write_vtk(&path, &particles).unwrap();
    assert_vtk_holds(&path, &particles);
}

#[test]
fn vtk_2d_reads_back_bit_exactly_through_vtkio() {
    vtk_round_trip::<DVec2>();
}

#[test]
fn vtk_3d_reads_back_bit_exactly_through_vtkio() {
    vtk_round_trip::<DVec3>();
}

#[test]
fn vtk_of_no_particles_is_a_valid_empty_grid() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("empty.vtk");
    write_vtk(&path, &Particles::<DVec3>::new()).unwrap();
    assert_vtk_holds(&path, &Particles::<DVec3>::new());
}

fn csv_round_trip<V: Vector>(header: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("state.csv");
    let particles = sample::<V>();
    write_csv(&path, &particles).unwrap();
    let mut reader = csv::Reader::from_path(&path).unwrap();
    assert_eq!(reader.headers().unwrap(), header);
    let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), particles.len(), "one row per particle");
    for (i, row) in rows.iter().enumerate() {
        assert_eq!(&row[0], particles.id[i].to_string(), "id of particle {i}");
        let kind = if particles.kind[i] == Kind::Fluid {
            "fluid"
        } else {
            "wall"
        };
        assert_eq!(&row[1], kind, "kind of particle {i}");
        let numbers: Vec<f64> = row.iter().skip(2).map(|f| f.parse().unwrap()).collect();
        let mut want = Vec::new();
        for v in [particles.position[i], particles.velocity[i]] {
            want.extend((0..V::DIM).map(|axis| v.component(axis)));
        }
        want.extend([
            particles.density[i],
            particles.pressure[i],
            particles.mass[i],
        ]);
        assert_bits_eq(&format!("row {i}"), &numbers, &want);
    }
}

#[test]
fn csv_2d_reads_back_bit_exactly_and_has_no_z_columns() {
    let header = [
        "id", "kind", "x", "y", "vx", "vy", "density", "pressure", "mass",
    ];
    csv_round_trip::<DVec2>(&header);
}

#[test]
fn csv_3d_reads_back_bit_exactly() {
    let header = [
        "id", "kind", "x", "y", "z", "vx", "vy", "vz", "density", "pressure", "mass",
    ];
    csv_round_trip::<DVec3>(&header);
}

/// The (timestep, file) of every `DataSet` in a .pvd, checking the collection's frame.
fn pvd_entries(path: &Path) -> Vec<(f64, String)> {
    let text = fs::read_to_string(path).unwrap();
    assert!(text.starts_with("<?xml version=\"1.0\"?>\n"), "{text}");
    assert!(text.contains(r#"<VTKFile type="Collection""#), "{text}");
    assert!(
        text.trim_end().ends_with("</Collection>\n</VTKFile>"),
        "{text}"
    );
    let entries = text
        .lines()
        .filter(|l| l.trim_start().starts_with("<DataSet "));
    entries
        .map(|line| {
            assert!(line.contains(r#" group="" part="0" "#), "{line}");
            let time = attribute(line, "timestep").parse().unwrap();
            (time, attribute(line, "file").to_owned())
        })
        .collect()
}

fn attribute<'a>(line: &'a str, name: &str) -> &'a str {
    let start = line.find(&format!(" {name}=\"")).unwrap() + name.len() + 3;
    let length = line[start..].find('"').unwrap();
    &line[start..start + length]
}

#[test]
fn frame_series_lists_every_frame_with_its_time_after_each_write() {
    let dir = tempfile::tempdir().unwrap();
    let folder = dir.path().join("run/frames");
    let mut series = FrameSeries::new(&folder, "frame").unwrap();
    let times = [0.0, 0.1 + 0.2, 1.0 / 3.0, 12.5];
    for (k, &time) in times.iter().enumerate() {
        let particles = shifted(&sample::<DVec2>(), time);
        let path = series.write_frame(&particles, time).unwrap();
        assert_eq!(path, folder.join(format!("frame_{k:05}.vtk")));
        assert_vtk_holds(&path, &particles);
        let entries = pvd_entries(&series.pvd_path());
        assert_eq!(entries.len(), k + 1, "entries after frame {k}");
        for (j, (t, file)) in entries.iter().enumerate() {
            assert_eq!(t.to_bits(), times[j].to_bits(), "timestep {t} of frame {j}");
            assert_eq!(file, &format!("frame_{j:05}.vtk"));
            assert!(folder.join(file).is_file(), "{file} exists");
        }
    }
    assert_eq!(series.pvd_path(), folder.join("frame.pvd"));
    assert_eq!(series.len(), times.len());
    let mut expected: Vec<String> = (0..times.len())
        .map(|k| format!("frame_{k:05}.vtk"))
        .collect();
    expected.push("frame.pvd".to_owned());
    expected.sort();
    assert_eq!(
        names(&folder),
        expected,
        "the frames and the .pvd, no temporary"
    );
}

/// The sorted file names in `folder`.
fn names(folder: &Path) -> Vec<String> {
    let mut names: Vec<String> = fs::read_dir(folder)
        .unwrap()
        .map(|entry| entry.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// Readers, and `find -name '*.vtk'`, take any file that ends in `.vtk`: a file being written
/// must not (it was `.frame_00017.vtk.PID.tmp.vtk`, and a reader picked up an empty one). It
/// is `NAME.TAG.tmp`, a new file of its own: a file named like another writer's temporary
/// (here the old fixed `NAME.tmp`) is neither reused nor removed.
#[test]
fn a_file_being_written_shows_only_as_a_tmp_temporary() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("frame_00017.vtk");
    fs::write(dir.path().join("frame_00017.vtk.tmp"), "someone's").unwrap();
    let mut during = Vec::new();
    write_atomically(&path, |w| {
        during = names(dir.path());
        w.write_all(b"frame")
    })
    .unwrap();
    assert_eq!(during.len(), 2, "folder during the write: {during:?}");
    let temporary = during.iter().find(|n| *n != "frame_00017.vtk.tmp").unwrap();
    assert!(
        temporary.starts_with("frame_00017.vtk.") && temporary.ends_with(".tmp"),
        "{temporary}"
    );
    assert_eq!(
        names(dir.path()),
        ["frame_00017.vtk", "frame_00017.vtk.tmp"],
        "folder after the write (control: the real name appears)"
    );
    assert_eq!(fs::read_to_string(&path).unwrap(), "frame");
    assert_eq!(
        fs::read_to_string(dir.path().join("frame_00017.vtk.tmp")).unwrap(),
        "someone's"
    );
}

#[test]
fn frame_series_rejects_a_time_that_is_not_after_the_last_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let mut series = FrameSeries::new(dir.path(), "frame").unwrap();
    let particles = sample::<DVec3>();
    series.write_frame(&particles, 0.5).unwrap();
    for bad in [0.5, 0.25, f64::NAN, f64::INFINITY] {
        let err = series.write_frame(&particles, bad).unwrap_err();
        assert!(matches!(err, OutputError::FrameTime { .. }), "{bad}: {err}");
        assert!(err.to_string().contains("increasing"), "{err}");
    }
    assert!(matches!(
        FrameSeries::new(dir.path().join("other"), "f")
            .unwrap()
            .write_frame(&particles, f64::NAN),
        Err(OutputError::FrameTime { .. })
    ));
    assert_eq!(series.len(), 1);
    assert_eq!(pvd_entries(&series.pvd_path()).len(), 1);
    assert!(!dir.path().join("frame_00001.vtk").exists());
}

/// Tests run as root, so permission bits stop nothing: the folder is a file instead.
#[test]
fn a_folder_that_is_a_file_is_an_output_error() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("not-a-folder");
    fs::write(&file, "x").unwrap();
    let particles = sample::<DVec2>();
    let csv = write_csv(&file.join("state.csv"), &particles).unwrap_err();
    let vtk = write_vtk(&file.join("state.vtk"), &particles).unwrap_err();
    for err in [csv, vtk] {
        assert!(matches!(err, OutputError::Write { .. }), "{err}");
        assert!(err.to_string().contains("not-a-folder"), "{err}");
    }
    let err = FrameSeries::new(file.join("frames"), "frame").unwrap_err();
    assert!(matches!(err, OutputError::CreateFolder { .. }), "{err}");
    assert_eq!(fs::read_to_string(&file).unwrap(), "x", "file untouched");
}

#[test]
fn a_frame_that_cannot_be_written_is_not_listed() {
    let dir = tempfile::tempdir().unwrap();
    let folder = dir.path().join("frames");
    let mut series = FrameSeries::new(&folder, "frame").unwrap();
    fs::remove_dir(&folder).unwrap();
    fs::write(&folder, "x").unwrap();
    let err = series.write_frame(&sample::<DVec2>(), 0.0).unwrap_err();
    assert!(matches!(err, OutputError::Write { .. }), "{err}");
    assert!(series.is_empty(), "a failed frame is not counted");
}
