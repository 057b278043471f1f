//! Per-group history columns (issue 9, item 5): `<group>.u_x|u_y|u_z|u_n`
//! for every surface group and `<group>.outflow` (m³/s) for drained ones.
//! On the confined cylinder they must agree with the paper's columns,
//! which are computed independently (Probes): top.u_z is the top's mean
//! u_z, and top.outflow the top's outflow velocity times its area.

mod common;
use common::scratch_dir;

#[test]
fn group_columns_agree_with_the_paper_columns() {
    let out = scratch_dir("observables");
    let (code, err, _) = common::run_coarse_cylinder(&out, &["time.t_end=20", "output.times=[]"]);
    assert_eq!(code, Some(0), "{err}");
    let (head, rows) = common::read_history(&out);
    let col = |n: &str| common::column(&head, n);
    // The top's P2 area on the graded mesh; the coarse one's is within the
    // 1e-3 bound below (both are polygons of the same circle).
    let area = 19.6197e-6;
    let mut checked = 0;
    for v in rows.iter().skip(1) {
        let u_top = v[col("top_displacement")];
        // The same quadrature of the same field: to round-off.
        assert!((v[col("top.u_z")] - u_top).abs() <= 1e-12 * u_top.abs());
        // The top's outward normal is +z.
        assert!((v[col("top.u_n")] - u_top).abs() <= 1e-9 * u_top.abs());
        // The lateral wall holds u_x = u_y = 0: no normal motion.
        assert!(v[col("lateral.u_n")].abs() <= 1e-12 * u_top.abs());
        assert_eq!(v[col("bottom.u_z")], 0.0);
        // m³/s against (m/s) × area: the area is known to 4 digits here.
        let q = v[col("top_outflow")] * area;
        assert!(
            (v[col("top.outflow")] - q).abs() <= 1e-3 * q.abs(),
            "{} {q}",
            v[col("top.outflow")]
        );
        checked += 1;
    }
    assert!(checked > 10);
    assert!(
        !head.iter().any(|h| h == "lateral.outflow"),
        "the wall is not drained"
    );
}

#[test]
fn output_groups_selects_the_group_columns() {
    let out = scratch_dir("observables-selected");
    let (code, err, _) = common::run_coarse_cylinder(
        &out,
        &["time.t_end=1", "output.times=[]", "output.groups=[\"top\"]"],
    );
    assert_eq!(code, Some(0), "{err}");
    let text = std::fs::read_to_string(out.join("history.csv")).unwrap();
    let head = text.lines().next().unwrap();
    assert!(
        head.ends_with(",top.u_x,top.u_y,top.u_z,top.u_n,top.outflow"),
        "{head}"
    );
    assert!(
        !head.contains("bottom.u_") && !head.contains("lateral.u_"),
        "{head}"
    );
    // A name that is not a surface group is refused, listing the groups.
    let (code, err, _) = common::run_coarse_cylinder(&out, &["output.groups=[\"tops\"]"]);
    assert_eq!(code, Some(3));
    assert!(
        err.contains("output.groups[0]: \"tops\" is not a surface group")
            && err.contains("it has: bottom, lateral, top"),
        "{err}"
    );
}

/// `[[output.probe]]` records u, p and J at points. In confined compression
/// the exact fields are uniform across the section, so a probe on the axis
/// must agree with the paper's face-mean columns up to the discrete
/// pressure's lateral ripple (2.2% of p at 20 s on the graded mesh; the
/// coarse one's is below the 3% used here). The loaded top is not quite
/// flat either, for the same reason: its centre is 0.8% off the face mean
/// at 20 s on the coarse mesh (2% allowed), and inside, the section moves
/// sideways by less than 1% of u_top where the exact solution has none.
#[test]
fn probes_record_the_fields_at_points() {
    let out = scratch_dir("observables-probes");
    let (code, err, _) = common::run_coarse_cylinder(
        &out,
        &[
            "time.t_end=20",
            "output.times=[]",
            "output.probe=[{name = \"base\", at = [0.0, 0.0, 0.0]}, {at = [0.0, 0.0, 2e-3]}, {name = \"mid\", at = [1e-3, 0.5e-3, 1e-3]}]",
        ],
    );
    assert_eq!(code, Some(0), "{err}");
    let (head, rows) = common::read_history(&out);
    let col = |n: &str| common::column(&head, n);
    let end = rows.last().unwrap();
    for c in ["base.p", "base.J", "probe1.u_z", "mid.u_x", "mid.p"] {
        assert!(end[col(c)].is_finite(), "{c}");
    }
    let (p, j) = (end[col("p_bottom")], end[col("j_bottom")]);
    assert!(
        (end[col("base.p")] - p).abs() < 0.03 * p.abs(),
        "{} {p}",
        end[col("base.p")]
    );
    assert!(
        (end[col("base.J")] - j).abs() < 0.03 * (1.0 - j),
        "{} {j}",
        end[col("base.J")]
    );
    assert_eq!(end[col("base.u_z")], 0.0, "the bottom is held");
    let u = end[col("top_displacement")];
    assert!(
        (end[col("probe1.u_z")] - u).abs() < 0.02 * u.abs(),
        "{} {u}",
        end[col("probe1.u_z")]
    );
    assert!(
        end[col("mid.u_x")].abs() < 1e-2 * u.abs(),
        "confined: lateral motion {} against u_top {u}",
        end[col("mid.u_x")]
    );
    // A point outside the sample is refused, naming the key and the place.
    let (code, err, _) = common::run_coarse_cylinder(
        &scratch_dir("observables-probe-outside"),
        &["output.probe=[{at = [3e-3, 0.0, 1e-3]}]"],
    );
    assert_eq!(code, Some(3), "{err}");
    assert!(
        err.contains("output.probe[0].at") && err.contains("3.000, 0.000, 1.000) mm is not inside"),
        "{err}"
    );
    // A point in the box's corner, beside the round sample: the nearest
    // node is named (the box alone read as if the point were inside).
    let (code, err, _) = common::run_coarse_cylinder(
        &scratch_dir("observables-probe-corner"),
        &["output.probe=[{at = [2.4e-3, 2.4e-3, 1e-3]}]"],
    );
    assert_eq!(code, Some(3), "{err}");
    assert!(
        err.contains("within the mesh's bounding box but in no element")
            && err.contains("the nearest node is"),
        "{err}"
    );
}

#[test]
fn a_vertex_where_drained_faces_meet_is_split_between_their_groups() {
    // The coarse cylinder drained at the top and the lateral wall: the
    // rim vertices carry the fluid of both. Each group gets the share of
    // the drained corner areas around a vertex that are its own, so the
    // shares of every vertex add to 1 (the groups' outflows add to the
    // whole) and a rim vertex is split; before, it went whole to the
    // first group (a plug's two mirror-image faces differed by 14–20%).
    use biphasic::physics::observe::drained_shares;
    let text = std::fs::read_to_string("cases/paper/cylinder_confined.toml").unwrap()
        + "\n[[boundary]]\ngroup = \"lateral\"\nkind = \"pressure\"\n";
    let case = common::write_case(
        "shares",
        &text.replace(
            "../../meshes/cylinder_graded.msh",
            &std::fs::canonicalize("meshes/cylinder_coarse.msh")
                .unwrap()
                .display()
                .to_string(),
        ),
    );
    let loaded = biphasic::case::load(&case, &[]).unwrap();
    let setup = loaded.case.setup_3d(&case).unwrap();
    let mesh = setup.mesh.clone();
    let pb = biphasic::physics::Problem3d::new(setup).unwrap();
    let (top, lateral) = (
        mesh.group("top", 2).unwrap(),
        mesh.group("lateral", 2).unwrap(),
    );
    let mut sum: std::collections::BTreeMap<usize, f64> = Default::default();
    let (a, b) = (drained_shares(&pb, top), drained_shares(&pb, lateral));
    for &(row, w) in a.iter().chain(&b) {
        assert!(w > 0.0 && w <= 1.0, "share {w}");
        *sum.entry(row).or_insert(0.0) += w;
    }
    assert!(
        sum.values().all(|s| (s - 1.0).abs() < 1e-12),
        "shares add to 1"
    );
    let split = a.iter().filter(|(_, w)| *w < 1.0).count();
    assert!(split > 0, "the rim vertices are shared");
    assert_eq!(split, b.iter().filter(|(_, w)| *w < 1.0).count());
}
