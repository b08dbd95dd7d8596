//! Hand-written VTK XML UnstructuredGrid (`.vtu`) particle snapshots and `.pvd` time series.
//!
//! Layout: raw little-endian appended data with `header_type="UInt64"` (each block is a u64
//! byte count followed by the data), points as (x, y, 0), one `VTK_VERTEX` cell per particle.

use super::atomic::{write_atomic, AtomicFile};
use std::fmt::Write as _;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// Per-particle data of one point-data array.
#[derive(Debug, Clone, Copy)]
pub enum FieldData<'a> {
    /// Float64 scalar.
    Scalar(&'a [f64]),
    /// Float64 planar vector, written as 3 components (x, y, 0).
    Vector2(&'a [[f64; 2]]),
    /// Symmetric tensor `[xx, yy, xy, zz]`, written as 9 components row-major
    /// (xx xy 0; xy yy 0; 0 0 zz).
    Tensor4(&'a [[f64; 4]]),
    /// Int32 scalar (e.g. material id).
    Int32(&'a [i32]),
    /// UInt64 scalar (e.g. particle id).
    UInt64(&'a [u64]),
}

impl FieldData<'_> {
    fn len(&self) -> usize {
        match self {
            Self::Scalar(v) => v.len(),
            Self::Vector2(v) => v.len(),
            Self::Tensor4(v) => v.len(),
            Self::Int32(v) => v.len(),
            Self::UInt64(v) => v.len(),
        }
    }

    fn vtk_type(&self) -> (&'static str, usize) {
        match self {
            Self::Scalar(_) => ("Float64", 1),
            Self::Vector2(_) => ("Float64", 3),
            Self::Tensor4(_) => ("Float64", 9),
            Self::Int32(_) => ("Int32", 1),
            Self::UInt64(_) => ("UInt64", 1),
        }
    }

    fn encode(&self, out: &mut Vec<u8>) {
        let mut f = |x: f64| out.extend_from_slice(&x.to_le_bytes());
        match self {
            Self::Scalar(v) => v.iter().for_each(|&x| f(x)),
            Self::Vector2(v) => v.iter().flat_map(|a| [a[0], a[1], 0.0]).for_each(f),
            Self::Tensor4(v) => v
                .iter()
                .flat_map(|t| [t[0], t[2], 0.0, t[2], t[1], 0.0, 0.0, 0.0, t[3]])
                .for_each(f),
            Self::Int32(v) => v
                .iter()
                .for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
            Self::UInt64(v) => v
                .iter()
                .for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
        }
    }
}

/// A named point-data array.
#[derive(Debug, Clone, Copy)]
pub struct Field<'a> {
    /// Array name shown in ParaView.
    pub name: &'a str,
    /// The values, one entry per point.
    pub data: FieldData<'a>,
}

impl<'a> Field<'a> {
    /// Convenience constructor.
    pub fn new(name: &'a str, data: FieldData<'a>) -> Self {
        Self { name, data }
    }
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// XML attributes and raw bytes of one appended `DataArray`.
type Array = (String, Vec<u8>);

fn invalid(msg: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, msg)
}

/// Write particles and their fields to `path` (atomically). Every field must have
/// `points.len()` entries, otherwise an `InvalidInput` error naming the field is returned.
pub fn write_vtu(path: &Path, points: &[[f64; 2]], fields: &[Field]) -> io::Result<()> {
    let n = points.len();
    for f in fields {
        if f.data.len() != n {
            return Err(invalid(format!(
                "{}: field '{}' has {} entries, expected {n}",
                path.display(),
                f.name,
                f.data.len()
            )));
        }
    }
    let le =
        |it: &mut dyn Iterator<Item = u64>| -> Vec<u8> { it.flat_map(u64::to_le_bytes).collect() };
    let encode = |d: FieldData| {
        let mut v = Vec::with_capacity(n * d.vtk_type().1 * 8);
        d.encode(&mut v);
        v
    };
    let point_data = fields.iter().map(|f| {
        let (ty, nc) = f.data.vtk_type();
        let name = xml_escape(f.name);
        let attrs = format!(r#"type="{ty}" Name="{name}" NumberOfComponents="{nc}""#);
        (attrs, encode(f.data))
    });
    let sections: [(&str, Vec<Array>); 3] = [
        ("PointData", point_data.collect()),
        (
            "Points",
            vec![(
                r#"type="Float64" Name="Points" NumberOfComponents="3""#.into(),
                encode(FieldData::Vector2(points)),
            )],
        ),
        (
            "Cells",
            vec![
                (
                    r#"type="Int64" Name="connectivity""#.into(),
                    le(&mut (0..n as u64)),
                ),
                (
                    r#"type="Int64" Name="offsets""#.into(),
                    le(&mut (1..=n as u64)),
                ),
                (r#"type="UInt8" Name="types""#.into(), vec![1u8; n]), // VTK_VERTEX
            ],
        ),
    ];
    let mut xml = format!("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <UnstructuredGrid>\n    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">\n");
    let mut offset = 0;
    for (tag, arrays) in &sections {
        let _ = writeln!(xml, "      <{tag}>");
        for (attrs, data) in arrays {
            let _ = writeln!(
                xml,
                r#"        <DataArray {attrs} format="appended" offset="{offset}"/>"#
            );
            offset += 8 + data.len();
        }
        let _ = writeln!(xml, "      </{tag}>");
    }
    xml.push_str("    </Piece>\n  </UnstructuredGrid>\n  <AppendedData encoding=\"raw\">\n   _");

    let mut file = AtomicFile::create(path)?;
    file.write_all(xml.as_bytes())?;
    for (_, data) in sections.iter().flat_map(|s| &s.1) {
        file.write_all(&(data.len() as u64).to_le_bytes())?;
        file.write_all(data)?;
    }
    file.write_all(b"\n  </AppendedData>\n</VTKFile>\n")?;
    file.commit()
}

/// A ParaView `.pvd` collection, rewritten atomically after every [`PvdSeries::add`] so a
/// crashed run still opens.
#[derive(Debug, Clone)]
pub struct PvdSeries {
    dir: PathBuf,
    basename: String,
    entries: Vec<(f64, String)>,
}

impl PvdSeries {
    /// A series whose index file is `dir/basename.pvd`.
    pub fn new(dir: impl Into<PathBuf>, basename: &str) -> Self {
        Self {
            dir: dir.into(),
            basename: basename.to_string(),
            entries: Vec::new(),
        }
    }

    /// Path of the `.pvd` file.
    pub fn path(&self) -> PathBuf {
        self.dir.join(format!("{}.pvd", self.basename))
    }

    /// Suggested snapshot file name for output number `index`: `basename_000042.vtu`.
    pub fn file_name(&self, index: usize) -> String {
        format!("{}_{index:06}.vtu", self.basename)
    }

    /// Number of datasets listed.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// True if no dataset was added yet.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The datasets listed so far (time, file name), for restart checkpoints.
    pub fn entries(&self) -> &[(f64, String)] {
        &self.entries
    }

    /// Continues a series whose first datasets were `entries` (a resumed run).
    pub fn resume(dir: impl Into<PathBuf>, basename: &str, entries: Vec<(f64, String)>) -> Self {
        Self {
            entries,
            ..Self::new(dir, basename)
        }
    }

    /// Append a dataset (`file_name` relative to the `.pvd` directory) and rewrite the file.
    pub fn add(&mut self, time: f64, file_name: &str) -> io::Result<()> {
        if !time.is_finite() {
            return Err(invalid(format!(
                "{}: non-finite time {time}",
                self.path().display()
            )));
        }
        self.entries.push((time, file_name.to_string()));
        let mut s = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n");
        for (t, f) in &self.entries {
            let f = xml_escape(f);
            let _ = writeln!(
                s,
                r#"    <DataSet timestep="{t:e}" group="" part="0" file="{f}"/>"#
            );
        }
        s.push_str("  </Collection>\n</VTKFile>\n");
        write_atomic(self.path(), s.as_bytes())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::atomic::tests::tmpdir;

    fn attr<'a>(tag: &'a str, key: &str) -> &'a str {
        let pat = format!(" {key}=\"");
        let i = tag
            .find(&pat)
            .unwrap_or_else(|| panic!("no {key} in {tag}"))
            + pat.len();
        &tag[i..i + tag[i..].find('"').unwrap()]
    }

    /// Parse back: (name, type, ncomp, raw bytes) for every DataArray.
    fn parse(bytes: &[u8]) -> Vec<(String, String, usize, Vec<u8>)> {
        let marker = bytes.windows(4).position(|w| w == b"   _").unwrap() + 4;
        let head = std::str::from_utf8(&bytes[..marker]).unwrap();
        assert!(head.contains(r#"header_type="UInt64""#) && head.contains(r#"encoding="raw""#));
        let data = &bytes[marker..];
        head.split("<DataArray")
            .skip(1)
            .map(|t| {
                let t = &t[..t.find("/>").unwrap()];
                let off: usize = attr(t, "offset").parse().unwrap();
                let len = u64::from_le_bytes(data[off..off + 8].try_into().unwrap()) as usize;
                let nc = if t.contains("NumberOfComponents") {
                    attr(t, "NumberOfComponents").parse().unwrap()
                } else {
                    1
                };
                let raw = data[off + 8..off + 8 + len].to_vec();
                (attr(t, "Name").into(), attr(t, "type").into(), nc, raw)
            })
            .collect()
    }

    fn f64s(b: &[u8]) -> Vec<u64> {
        b.chunks(8)
            .map(|c| u64::from_le_bytes(c.try_into().unwrap()))
            .collect()
    }

    #[test]
    fn vtu_roundtrip_and_pvd() {
        let d = tmpdir("vtu");
        let p = d.join("s.vtu");
        let pts = [[0.1, -2.5], [1e-300, 3.0], [f64::MAX, 0.0]];
        let pr = [1.5, -0.0, f64::NAN];
        let vel = [[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]];
        let sig = [[1.0, 2.0, 3.0, 4.0]; 3];
        let mat = [0, -7, i32::MAX];
        let id = [0, 1, u64::MAX];
        let fields = [
            Field::new("p<&>", FieldData::Scalar(&pr)),
            Field::new("v", FieldData::Vector2(&vel)),
            Field::new("sigma", FieldData::Tensor4(&sig)),
            Field::new("mat", FieldData::Int32(&mat)),
            Field::new("id", FieldData::UInt64(&id)),
        ];
        write_vtu(&p, &pts, &fields).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        assert!(bytes.ends_with(b"</VTKFile>\n"));
        let arr = parse(&bytes);
        let names: Vec<_> = arr.iter().map(|a| a.0.as_str()).collect();
        assert_eq!(
            names,
            [
                "p&lt;&amp;&gt;",
                "v",
                "sigma",
                "mat",
                "id",
                "Points",
                "connectivity",
                "offsets",
                "types"
            ]
        );
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!((arr[0].1.as_str(), arr[0].2), ("Float64", 1));
        assert_eq!(f64s(&arr[0].3), bits(&pr));
        assert_eq!(arr[1].2, 3);
        assert_eq!(f64s(&arr[1].3), bits(&[1., 2., 0., 3., 4., 0., 5., 6., 0.]));
        assert_eq!(arr[2].2, 9);
        assert_eq!(
            f64s(&arr[2].3)[..9],
            bits(&[1., 3., 0., 3., 2., 0., 0., 0., 4.])
        );
        assert_eq!(arr[3].1, "Int32");
        let i32s: Vec<i32> = arr[3]
            .3
            .chunks(4)
            .map(|c| i32::from_le_bytes(c.try_into().unwrap()))
            .collect();
        assert_eq!(i32s, mat);
        assert_eq!(
            (arr[4].1.as_str(), f64s(&arr[4].3)),
            ("UInt64", id.to_vec())
        );
        let flat: Vec<f64> = pts.iter().flat_map(|q| [q[0], q[1], 0.0]).collect();
        assert_eq!(f64s(&arr[5].3), bits(&flat));
        assert_eq!(f64s(&arr[6].3), [0, 1, 2]);
        assert_eq!(f64s(&arr[7].3), [1, 2, 3]);
        assert_eq!(arr[8].3, [1, 1, 1]);

        // Length mismatch: InvalidInput naming the field, nothing written.
        let short = [1.0];
        let e = write_vtu(
            &d.join("bad.vtu"),
            &pts,
            &[Field::new("rho", FieldData::Scalar(&short))],
        )
        .unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
        assert!(e.to_string().contains("rho"));
        assert!(!d.join("bad.vtu").exists());

        // Optional cross-check with meshio when present (skipped silently otherwise).
        let ok = std::process::Command::new("python3")
            .args(["-c", "import meshio"])
            .output();
        if ok.map(|o| o.status.success()).unwrap_or(false) {
            let script = "import sys, meshio; m = meshio.read(sys.argv[1]); \
                assert m.points.shape == (3, 3); assert m.points[0, 1] == -2.5; \
                assert list(m.point_data['id']) == [0, 1, 2**64 - 1]; \
                assert m.point_data['sigma'].reshape(3, 9)[0, 8] == 4.0";
            let out = std::process::Command::new("python3")
                .args(["-c", script])
                .arg(&p)
                .output()
                .unwrap();
            assert!(
                out.status.success(),
                "meshio: {}",
                String::from_utf8_lossy(&out.stderr)
            );
        }

        let mut pvd = PvdSeries::new(&d, "run");
        pvd.add(0.0, &pvd.file_name(0)).unwrap();
        pvd.add(1.5e-6, "run_000001.vtu").unwrap();
        let s = std::fs::read_to_string(d.join("run.pvd")).unwrap();
        assert_eq!(s.matches("<DataSet").count(), 2);
        assert!(s.contains(r#"timestep="1.5e-6""#) && s.contains("run_000000.vtu"));
        assert!(pvd.add(f64::NAN, "x.vtu").is_err());
        let _ = std::fs::remove_dir_all(&d);
    }
}
