//! `meshhaze view`: the scene prepared and illuminated as for a render, then served to a
//! browser by the library's viewer until Ctrl-C.

use meshhaze::Result;
use meshhaze::renderer::Renderer;
use meshhaze::scene::{Method, Scene};
use meshhaze::viewer::{Address, Viewer};

use super::args::{ViewArgs, usage};
use super::progress::Bars;
use meshhaze::renderer::load_surfaces;

use super::{load_field, note, scene_spec};

pub fn view(args: &ViewArgs) -> Result<()> {
    let flags = &args.scene;
    let (mut spec, first_look) = scene_spec(flags)?;
    let one_view = [
        ("-o", flags.output.is_some()),
        ("--print-scene", flags.print_scene),
        ("--report", flags.report.is_some()),
        ("--save-camera", flags.save_camera.is_some()),
        ("--part", flags.part.is_some()),
        ("--method pathtrace", spec.method == Some(Method::PathTrace)),
    ];
    let refused = one_view
        .iter()
        .find(|(_, set)| *set)
        .map(|(flag, _)| *flag)
        .or_else(|| spec.many_frames_option());
    if let Some(flag) = refused {
        return Err(usage(format!(
            "{flag}: the viewer shows one field by the two-pass method; its page downloads images, scenes and cameras"
        )));
    }
    if let Some(path) = &flags.save_illumination {
        meshhaze::io::check_output(path, &[], "the illumination")?;
    }
    let surfaces = load_surfaces(&spec)?;
    let bounds = surfaces.as_ref().map(|s| s.bounds());
    let field = load_field(&spec)?;
    if first_look {
        spec.fill_first_look(&field);
    }
    let scene = Scene::resolve(spec, &field, bounds)?;
    let mut renderer = Renderer::new(field, surfaces, scene)?;
    if let Some(path) = &flags.illumination {
        renderer.use_illumination(path)?;
        note(format!("illumination read from {}", path.display()));
    } else if let Some(path) = &flags.save_illumination {
        // Saved before serving: pass 1 runs here, with its bars on stderr.
        renderer.illuminate(&Bars::new(flags.quiet))?;
        renderer.save_illumination(path)?;
        note(format!("wrote {}", path.display()));
    }
    let viewer = Viewer::start(
        renderer,
        Address {
            host: args.host,
            port: args.port,
        },
    )?;
    let url = viewer.url();
    if !args.host.is_loopback() {
        note(format!(
            "warning: listening on {}: anyone who reaches this address can render",
            args.host
        ));
    }
    note(format!("serving {url} (Ctrl-C ends)"));
    let stopper = viewer.stopper();
    ctrlc::set_handler(move || stopper.stop())
        .map_err(|e| usage(format!("cannot catch Ctrl-C: {e}")))?;
    if !args.no_browser {
        open_browser(&url);
    }
    viewer.run();
    note("stopped");
    Ok(())
}

/// Opens `url` in the desktop's browser, or says to.
fn open_browser(url: &str) {
    let opener = if cfg!(target_os = "macos") {
        "open"
    } else {
        "xdg-open"
    };
    let opened = std::process::Command::new(opener)
        .arg(url)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn();
    if opened.is_err() {
        note(format!("open {url} in a browser ({opener} is not here)"));
    }
}
