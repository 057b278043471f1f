//! The informational commands: `laws` (the β laws' table) and `mesh-info`
//! (a gmsh mesh's counts, groups, size and quality).

use crate::error::Result;
use crate::material::NamedBeta;
use std::fmt::Write as _;
use std::path::Path;

/// The table `biphasic laws` prints.
pub fn laws_table() -> String {
    let mut s = String::from("beta = c0 * kappa^c1 * phi_f^c2 * tau^c3   [1/m],  kappa = mu_f * k_eq [m^2]   (Table 1; c3 = 0)\n\n");
    let _ = writeln!(
        s,
        "{:<16} {:<18} {:>12} {:>8} {:>8}",
        "name", "law", "c0", "c1", "c2"
    );
    for l in NamedBeta::ALL {
        let (c0, c1, c2) = l.coefficients();
        let _ = writeln!(
            s,
            "{:<16} {:<18} {:>12.5e} {:>8.4} {:>8.4}",
            l.name(),
            l.authors(),
            c0,
            c1,
            c2
        );
    }
    s.push_str("\nAlso: forchheimer.beta = { c0, c1, c2, c3, tau } (custom) or a number (constant beta, 1/m);\nmodel.flow = \"darcy\" for f = 1.\n");
    s
}

/// `biphasic mesh-info`.
pub fn mesh_info(path: &Path) -> Result<()> {
    let m = crate::mesh::read(path)?;
    let q = crate::mesh::Quality::of(&m);
    let (lo, hi) = m.bounding_box();
    println!(
        "{}: {} nodes, {} tetrahedra (10-node{}), {} boundary triangles",
        path.display(),
        m.nodes.len(),
        m.tets.len(),
        if m.upgraded {
            ", upgraded from 4-node"
        } else {
            ""
        },
        m.faces.len()
    );
    for (i, g) in m.groups.iter().enumerate() {
        let (count, what) = match g.dim {
            3 => (
                m.tet_group.iter().filter(|&&x| x == i).count(),
                "tetrahedra",
            ),
            2 => (m.faces.iter().filter(|f| f.group == i).count(), "triangles"),
            _ => (m.group_nodes(i).len(), "nodes"),
        };
        println!(
            "  group {:<12} dim {} tag {:>3}: {count} {what}",
            g.name, g.dim, g.tag
        );
    }
    println!(
        "bounding box     [{:.4e}, {:.4e}] × [{:.4e}, {:.4e}] × [{:.4e}, {:.4e}] m",
        lo.x, hi.x, lo.y, hi.y, lo.z, hi.z
    );
    println!("volume           {:.6e} m³", q.total_volume);
    println!(
        "element volume   min {:.3e}, max {:.3e} m³",
        q.min_volume, q.max_volume
    );
    println!(
        "quality          worst edge ratio {:.2}, worst shape measure {:.3} (1 = regular)",
        q.worst_edge_ratio, q.worst_shape
    );
    Ok(())
}
