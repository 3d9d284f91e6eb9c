//! `back --robot` / `--config` and `back config show` (robots.md §2.1) through the real binary:
//! the demo program, focus, errors with their exit statuses, and the resolved configs. The
//! outputs are pinned by insta.

mod common;

use common::{scratch, text};
use std::process::{Command, Output};

fn back(args: &[&str], dir: &std::path::Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_back")).args(args).current_dir(dir).output().expect("back runs")
}

fn repo() -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn the_readme_demo_prints_the_raster_height_map() {
    let o = back(
        &["--robot", "baxter_left", "--scene", "scenes/raster.toml", "--fast", "examples/baxter_raster.back"],
        &repo(),
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    insta::assert_snapshot!("robot_demo_raster", text(&o.stdout));
}

#[test]
fn focus_picks_the_machine_that_runs_the_program() {
    let o = back(
        &["--robot", "baxter", "--focus", "baxter_right", "--fast", "-e", "machineName print leftOrRightArm"],
        &repo(),
    );
    assert_eq!((text(&o.stdout).as_str(), o.status.code()), ("baxter_right\n", Some(0)));
    let o = back(&["--robot", "baxter", "--focus", "baxter_middle", "-e", "1"], &repo());
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(
        text(&o.stderr),
        "back: --focus: no machine named `baxter_middle` (machines: baxter_left, baxter_right)\n"
    );
}

#[test]
fn a_refused_robot_word_is_a_rendered_error_and_exit_1() {
    let o = back(&["--robot", "baxter_left", "--fast", "-e", "0.01 setGridSize\n1.0 setGridSize xUp"], &repo());
    assert_eq!(o.status.code(), Some(1));
    insta::assert_snapshot!("robot_error_outside_fence", text(&o.stderr));
}

#[test]
fn bad_robot_names_configs_and_backends_exit_2_before_anything_starts() {
    let o = back(&["--robot", "baxtor", "-e", "1"], &repo());
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).starts_with("back: unknown robot `baxtor` (expected one of: baxter, pr2,"),
        "{}",
        text(&o.stderr)
    );

    let d = scratch("robot_cli_configs");
    std::fs::write(d.join("broken.toml"), "name = \"arm\"\nkind = \"baxtor\"\nbackend = \"sim\"\n").expect("file");
    std::fs::write(
        d.join("extra.toml"),
        "name = \"arm2\"\nkind = \"baxter\"\nbackend = \"sim\"\nside = \"left\"\nwheels = 4\n",
    )
    .expect("file");
    let o = back(&["--config", "broken.toml", "--config", "extra.toml", "-e", "1"], &d);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(text(&o.stdout), "", "no machine started");
    insta::assert_snapshot!("robot_config_errors", text(&o.stderr));

    // Without the feature a ros2 config cannot start; with it, a ros2 arm nobody serves starts
    // after the fresh-state wait and says so.
    #[cfg(not(feature = "ros2"))]
    {
        let o = back(&["--robot", "baxter_left", "--backend", "ros2", "-e", "1"], &repo());
        assert_eq!(o.status.code(), Some(2));
        assert!(text(&o.stderr).contains("ros2"), "{}", text(&o.stderr));
    }
    #[cfg(feature = "ros2")]
    {
        let domain = back_robots::ros2::test_domain().to_string();
        let o = back(&["--robot", "baxter_left", "--backend", "ros2", "--domain", &domain, "-e", "1 print"], &repo());
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
        assert!(
            text(&o.stderr).contains("`baxter_left`: no state on /robot/limb/left/endpoint_pose yet"),
            "{}",
            text(&o.stderr)
        );
    }
}

#[test]
fn config_show_prints_the_resolved_toml() {
    let o = back(&["config", "show", "--robot", "baxter_left"], &repo());
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    insta::assert_snapshot!("config_show_baxter_left", text(&o.stdout));
}
