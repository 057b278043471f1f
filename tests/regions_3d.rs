//! Regions (issue 9, item 2): one material per physical volume group.
//! Cartilage bonded to a stiff bone layer, in confined compression: once
//! drained, each layer sits at the uniform strain its own solid gives under
//! the load, so the top moves by (J_c − 1) L_c + (J_b − 1) L_b. A single
//! material would give one J for both.

mod common;
use biphasic::material::HolmesMow;
use common::scratch_dir;

fn case(regions: &str) -> common::CaseFile {
    case_with_flow("darcy", regions)
}

fn case_with_flow(flow: &str, regions: &str) -> common::CaseFile {
    let text = common::case_head_3d("meshes/bilayer_column.msh", flow)
        + &format!(
            r#"
[conductivity]
law = "holmes-mow"
k0R = 1e-12
m0 = 0.0848
m1 = 4.638

[geometry]

[load]
kind = "ramp-hold"
traction = -1e5
t_ramp = 1.0

[time]
t_end = 100.0
rtol = 1e-4

{boundaries}
[[boundary]]
group = "top"
kind = "follower-pressure"
{regions}"#,
            boundaries = common::confined_boundaries("sides")
        );
    common::write_case(&format!("regions-{flow}-{}", regions.len()), &text)
}

const BONE: &str = r#"
[[region]]
group = "cartilage"

[[region]]
group = "bone"
solid = { law = "holmes-mow", Hm = 0.4e9, b = 1.105, nu = 0.0 }
conductivity = { law = "constant", k0R = 1e-15 }
"#;

/// The root of Psc(J) = T for a Holmes–Mow solid [45].
fn drained_j(hm: f64, traction: f64) -> f64 {
    let s = HolmesMow::from_hm_nu(hm, 0.0, 1.105);
    let (mut lo, mut hi) = (0.2 + 1e-9, 1.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if s.uniaxial_stress(mid).0 < traction {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn cartilage_on_bone_drains_to_each_layers_own_strain() {
    let out = scratch_dir("regions-run");
    let path = case(BONE);
    let (code, err, _) = common::run_case_file(&path, &out, &[]);
    assert_eq!(code, Some(0), "{err}");
    let (head, rows) = common::read_history(&out);
    let u_top = rows[rows.len() - 1][common::column(&head, "top_displacement")];
    let (jc, jb) = (drained_j(0.407e6, -1e5), drained_j(0.4e9, -1e5));
    let expected = (jc - 1.0) * 1.5e-3 + (jb - 1.0) * 0.5e-3;
    // Consolidation is over by e^(−20) at 100 s, and the drained field
    // (uniform strain per layer) is exact in P2. Measured 1e-11; 1e-6
    // leaves room for another machine's rounding and step sequence.
    assert!(
        (u_top - expected).abs() < 1e-6 * expected.abs(),
        "u_top {u_top:e} m against {expected:e} (J cartilage {jc}, bone {jb})"
    );
    // The bone barely moves: one material for both would give 4/3 of the
    // cartilage's displacement, 33% more.
    assert!((jb - 1.0).abs() < 3e-4);
}

#[test]
fn every_volume_group_needs_its_region() {
    let check = |regions: &str| {
        let path = case(regions);
        let (code, err, _) = common::run_cli(&["check", path.to_str().unwrap()]);
        (code, err)
    };
    // No regions on a two-volume mesh: one material would be given to both.
    let (code, err) = check("");
    assert_eq!(code, Some(3));
    assert!(
        err.contains("region: ") && err.contains("2 volume groups (bone, cartilage)"),
        "{err}"
    );
    // A region missing.
    let (code, err) = check("\n[[region]]\ngroup = \"cartilage\"\n");
    assert_eq!(code, Some(3));
    assert!(
        err.contains("the volume group \"bone\"") && err.contains("has no [[region]]"),
        "{err}"
    );
    // A group that is not there, listing the ones that are.
    let (code, err) = check("\n[[region]]\ngroup = \"cartilage\"\n[[region]]\ngroup = \"bonez\"\n");
    assert_eq!(code, Some(3));
    assert!(
        err.contains("region[1].group: \"bonez\" is not a volume group"),
        "{err}"
    );
    // A region's own key is named with its index.
    let (code, err) = check(&BONE.replace("Hm = 0.4e9", "Hm = -1.0"));
    assert_eq!(code, Some(3));
    assert!(err.contains("region[1].solid.Hm"), "{err}");
}

#[test]
fn a_darcy_region_stays_out_of_the_mean_beta_and_the_heading_says_so() {
    // The same material in both layers, Forchheimer in both or in the
    // cartilage only: at t = 0 (J = 1) β is uniform where it is defined,
    // so ⟨β⟩ must be that one value in both runs. Before, the Darcy bone
    // (a quarter of the column) counted as β = 0: 0.75 of it.
    let both = "\n[[region]]\ngroup = \"cartilage\"\n[[region]]\ngroup = \"bone\"\n";
    let mixed = format!("{both}flow = \"darcy\"\n");
    let mut beta0 = Vec::new();
    for regions in [both, mixed.as_str()] {
        let path = case_with_flow("forchheimer", regions);
        let out = scratch_dir("regions-mixed-flow");
        let set = [
            "time.t_end=0.01",
            "output.times=[0.01]",
            "forchheimer.beta=\"tek\"",
        ];
        let (code, err, _) = common::run_case_file(&path, &out, &set);
        assert_eq!(code, Some(0), "{err}");
        let (head, rows) = common::read_history(&out);
        beta0.push(rows[0][common::column(&head, "mean_beta")]);
        let (_, out) = common::check_cli(&[path.to_str().unwrap(), "--set", set[2]]);
        let mixed_heading = out.contains("3D Darcy and Darcy–Forchheimer by region case");
        assert_eq!(mixed_heading, regions != both, "{out}");
    }
    // Both are the same sum of identical point values divided by the
    // volume they cover: equal to round-off (1e-12 relative).
    assert!(beta0[0] > 0.0, "{beta0:?}");
    assert!(
        (beta0[1] - beta0[0]).abs() < 1e-12 * beta0[0],
        "⟨β⟩ at t = 0: {beta0:?}"
    );
}

#[test]
fn what_every_region_sets_for_itself_is_not_swept_or_set_in_silence() {
    // The user trial of 2026-12-20: both regions with their own
    // conductivity, `sweep --k0r 1e-13,1e-15` gave two identical rows
    // labelled by the two values, and `--set conductivity.k0R` changed
    // nothing while check said "warnings none".
    let both_own = BONE.replacen(
        "[[region]]\ngroup = \"cartilage\"\n",
        "[[region]]\ngroup = \"cartilage\"\nconductivity = { law = \"constant\", k0R = 1e-13 }\n",
        1,
    );
    let path = case(&both_own);
    let out = scratch_dir("regions-sweep-same");
    let (code, err, _) = common::run_cli(&[
        "sweep",
        path.to_str().unwrap(),
        "--beta",
        "darcy",
        "--k0r",
        "1e-13,1e-15",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("darcy at k0R = 1e-13 and darcy at k0R = 1e-15 have the same materials")
            && err.contains("conductivity.k0R: every [[region]] sets its own conductivity"),
        "{err}"
    );
    assert!(!out.join("sweep.csv").exists(), "nothing run");
    let (_, stdout) =
        common::check_cli(&[path.to_str().unwrap(), "--set", "conductivity.k0R=1e-10"]);
    assert!(
        stdout.contains("conductivity.k0R: every [[region]] sets its own conductivity"),
        "{stdout}"
    );
    // With the bone alone setting its own, the top-level k0R is the
    // cartilage's: swept and set without a warning.
    let path = case(BONE);
    let (_, stdout) =
        common::check_cli(&[path.to_str().unwrap(), "--set", "conductivity.k0R=1e-10"]);
    assert!(!stdout.contains("every [[region]]"));
}
