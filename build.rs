//! Build script: only with the `petsc` feature does it do anything. It finds
//! PETSc through pkg-config (name `PETSc`) and emits the link flags.
//!
//! Debian installs the `.pc` file under
//! `/usr/lib/petscdir/<version>/<arch>-real/lib/pkgconfig`, which is not on
//! pkg-config's default path, so the directories under `PETSC_DIR` (if set)
//! and under `/usr/lib/petscdir` are added to `PKG_CONFIG_PATH` before the
//! search. The bindings in `src/solver/petsc/ffi.rs` assume 32-bit `PetscInt`
//! and `f64` scalars: the script reads `petscconf.h` and fails the build if
//! that installation says otherwise, rather than letting a mismatch corrupt
//! memory at run time.

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=PETSC_DIR");
    println!("cargo:rerun-if-env-changed=PKG_CONFIG_PATH");
    #[cfg(feature = "petsc")]
    petsc::link();
}

#[cfg(feature = "petsc")]
mod petsc {
    use std::path::{Path, PathBuf};

    /// pkg-config directories of the PETSc installations we know where to look for.
    fn candidates() -> Vec<PathBuf> {
        let mut dirs = Vec::new();
        if let Ok(d) = std::env::var("PETSC_DIR") {
            let d = PathBuf::from(d);
            dirs.push(d.join("lib/pkgconfig"));
            if let Ok(arch) = std::env::var("PETSC_ARCH") {
                dirs.push(d.join(arch).join("lib/pkgconfig"));
            }
        }
        // Debian: /usr/lib/petscdir/petsc3.18/x86_64-linux-gnu-real/lib/pkgconfig
        if let Ok(versions) = std::fs::read_dir("/usr/lib/petscdir") {
            let mut found: Vec<PathBuf> = versions
                .flatten()
                .flat_map(|v| std::fs::read_dir(v.path()).into_iter().flatten().flatten())
                .map(|a| a.path())
                .filter(|a| a.to_string_lossy().ends_with("-real"))
                .map(|a| a.join("lib/pkgconfig"))
                .filter(|p| p.is_dir())
                .collect();
            found.sort();
            // the newest version first
            found.reverse();
            dirs.extend(found);
        }
        dirs
    }

    pub fn link() {
        let mut path: Vec<PathBuf> = std::env::var_os("PKG_CONFIG_PATH")
            .map(|p| std::env::split_paths(&p).collect())
            .unwrap_or_default();
        path.extend(candidates());
        let joined = std::env::join_paths(&path).expect("PKG_CONFIG_PATH");
        std::env::set_var("PKG_CONFIG_PATH", &joined);
        let lib = match pkg_config::Config::new()
            .atleast_version("3.18")
            .probe("PETSc")
        {
            Ok(lib) => lib,
            Err(e) => panic!(
                "the `petsc` feature needs PETSc ≥ 3.18 (Debian: apt-get install \
                 libpetsc-real-dev), found through pkg-config as `PETSc`; searched \
                 PKG_CONFIG_PATH = {joined:?}: {e}"
            ),
        };
        for dir in &lib.include_paths {
            check_conf(&dir.join("petscconf.h"));
        }
        // `solver/petsc/mpi.rs` calls MPI itself (the replicated-state MPI
        // run's allreduce), so it links the MPI that PETSc was built on.
        if let Err(e) = pkg_config::Config::new().probe("mpi-c") {
            println!(
                "cargo:warning=pkg-config found no `mpi-c` ({e}); linking -lmpi from the default path"
            );
            println!("cargo:rustc-link-lib=mpi");
        }
    }

    /// The hand-written bindings fix PetscInt = i32 and PetscScalar = f64.
    fn check_conf(conf: &Path) {
        let Ok(text) = std::fs::read_to_string(conf) else {
            return;
        };
        println!("cargo:rerun-if-changed={}", conf.display());
        let defined = |m: &str| {
            text.lines().any(|l| {
                l.trim_start().starts_with("#define") && l.split_whitespace().nth(1) == Some(m)
            })
        };
        if defined("PETSC_USE_64BIT_INDICES") {
            panic!("{}: PETSc was built with 64-bit indices; src/solver/petsc/ffi.rs assumes 32-bit PetscInt", conf.display());
        }
        if defined("PETSC_USE_COMPLEX") || !defined("PETSC_USE_REAL_DOUBLE") {
            panic!("{}: PETSc is not a real double-precision build; ffi.rs assumes PetscScalar = f64 (Debian: libpetsc-real-dev, not -complex)", conf.display());
        }
    }
}
