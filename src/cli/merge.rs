//! `meshhaze merge PART... -o all.mhi`: the parts of one pass 1 into its illumination.

use meshhaze::Result;
use meshhaze::io::check_output;

use super::args::MergeArgs;
use super::note;

pub fn merge(args: &MergeArgs) -> Result<()> {
    check_output(&args.output, &[], "the illumination")?;
    let merged = meshhaze::pass::parts::merge(&args.parts, &args.output)?;
    let e = merged.sums.energy();
    note(format!(
        "merged {} parts: {} photons, {} interceptions, {} tet crossings; energy (W): emitted {:.6e}, absorbed {:.6e}, escaped {:.6e} (balance {:.1e})",
        merged.parts,
        merged.sums.photons,
        merged.sums.interceptions,
        merged.sums.tet_crossings,
        e.emitted,
        e.absorbed_medium,
        e.escaped,
        e.relative_residual()
    ));
    note(format!("wrote {}", args.output.display()));
    Ok(())
}
