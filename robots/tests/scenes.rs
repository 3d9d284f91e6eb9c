//! Scene files (robots.md §3.4): the shipped scenes hold what the spec says, and every bad
//! file gives one message naming the file, the line and the problem.

use back_robots::sim::{load_scene, parse_scene, shipped_scene, Scene, Shape, SCENES};

fn shipped(name: &str) -> Scene {
    match shipped_scene(name) {
        Some(Ok(s)) => s,
        Some(Err(e)) => panic!("{name}: {e}"),
        None => panic!("no shipped scene {name}"),
    }
}

#[test]
fn the_shipped_scenes_are_the_specs() {
    assert_eq!(SCENES.len(), 9);
    let t = shipped("tabletop");
    let table = t.table.as_ref().expect("a table");
    assert_eq!((table.surface_z, table.extent), (-0.172, [[-1.0, 1.5], [-1.5, 1.5]]));
    assert_eq!(table.texture.as_deref(), Some("magic_paper"));
    assert!(t.objects.is_empty() && t.walls.is_empty());
    assert_eq!(t.seed, 1);

    let s = shipped("infinite_scan");
    let at: Vec<[f64; 3]> = s.objects.iter().map(|o| o.at).collect();
    assert_eq!(at, vec![[-0.35, 0.56875, 0.0], [-0.25, 0.56875, 0.0], [-0.15, 0.56875, 0.0]]);
    assert!(s.objects.iter().all(|o| o.shape == Shape::Box && o.size == [0.08, 0.05, 0.05] && o.graspable));
    assert_eq!(s.table, t.table);

    // The two-arm example's scene: a graspable block in front of each arm.
    let b = shipped("two_blocks");
    let at: Vec<[f64; 3]> = b.objects.iter().map(|o| o.at).collect();
    assert_eq!(at, vec![[0.55, 0.35, 0.0], [0.55, -0.35, 0.0]]);
    assert!(b.objects.iter().all(|o| o.graspable) && b.table == t.table);

    let r = shipped("raster");
    assert_eq!(r.objects.len(), 1);
    assert_eq!((r.objects[0].size.as_slice(), r.objects[0].at), (&[0.04, 0.04, 0.05][..], [0.57, 0.48, 0.0]));
    assert_eq!(r.objects[0].height(), 0.05);

    let room = shipped("room.toml");
    assert!(room.table.is_none());
    assert_eq!(room.floor.as_ref().map(|f| f.z), Some(0.0));
    assert_eq!(room.walls.len(), 4);
    for w in &room.walls {
        assert!(w.from.iter().chain(&w.to).all(|v| v.abs() == 1.5), "walls at x, y = ±1.5");
    }

    let floor = shipped("scenes/floor.toml");
    assert!(floor.table.is_none() && floor.floor.as_ref().is_some_and(|f| f.z == 0.0 && f.texture.is_some()));

    let pr2 = shipped("pr2_room");
    let t = pr2.table.as_ref().expect("a table");
    let [[x0, x1], [y0, y1]] = t.extent;
    assert_eq!(t.surface_z, 0.72);
    assert!(((x1 - x0) - 1.2).abs() < 1e-12 && ((y1 - y0) - 0.8).abs() < 1e-12, "1.2 × 0.8 m");
    assert!(((x0 + x1) / 2.0 - 1.6).abs() < 1e-12 && (y0 + y1).abs() < 1e-12, "centred 1.6 m ahead");
    assert!(shipped_scene("moon").is_none());
}

#[test]
fn the_support_under_a_point_is_the_highest_surface() {
    let t = shipped("tabletop");
    assert_eq!(t.support_height(0.5, 0.5), Some(-0.172));
    assert_eq!(t.support_height(3.0, 0.0), Some(-0.9), "off the table: the floor");
    let room = shipped("room");
    assert_eq!(room.support_height(0.3, 0.3), Some(0.0));
}

/// `text` must fail with exactly `want` (file `x.toml`).
fn fails(text: &str, want: &str) {
    match parse_scene("x.toml", text) {
        Ok(_) => panic!("accepted: {text}"),
        Err(e) => assert_eq!(e.to_string(), want, "for {text}"),
    }
}

const TABLE: &str = "table = { surface_z = 0.0, extent = [[-1.0, 1.0], [-1.0, 1.0]] }\n";

#[test]
fn bad_files_name_file_line_and_problem() {
    fails(
        "seed = 1\ntabel = { surface_z = 0.0 }\n",
        "x.toml:2: unknown field `tabel`, expected one of `seed`, `table`, `floor`, `object`, `wall`, `light`, `water`",
    );
    fails(
        "seed = 1\nfloor = { z = 0.0, colour = [1, 2, 3] }\n",
        "x.toml:2: unknown field `colour`, expected one of `z`, `texture`, `color`",
    );
    fails("seed = \n", "x.toml:1: string values must be quoted, expected literal string");
    let obj = |body: &str| format!("{TABLE}\n[[object]]\n{body}\n");
    fails(
        &obj("name = \"a\"\nshape = \"sphere\"\nsize = [1.0]\nat = [0.0, 0.0, 0.0]"),
        "x.toml:5: unknown variant `sphere`, expected `box` or `cylinder`",
    );
    fails(
        &obj("name = \"a\"\nshape = \"box\"\nsize = [0.1, 0.1, 0.1]\nat = [0.0, 0.0, 0.0]\nlook = \"arch\"\ncolor = [1, 2, 3]"),
        "x.toml:3: [[object]] `a`: a look is drawn as itself: give look, or color or texture, not both",
    );
    fails(
        &obj("name = \"a\"\nshape = \"box\"\nsize = [0.1, 0.1, 0.1]\nat = [0.0, 0.0, 0.0]\nlook = \"../x\""),
        "x.toml:3: [[object]] `a`: look = \"../x\" is not an object name",
    );
    fails(
        &obj("name = \"a\"\nshape = \"box\"\nsize = [0.1, 0.1]\nat = [0.0, 0.0, 0.0]"),
        "x.toml:3: [[object]] `a`: a box needs size = [x, y, z] of positive numbers, found [0.1, 0.1]",
    );
    fails(
        &obj("name = \"a\"\nshape = \"cylinder\"\nsize = [0.1, -0.1]\nat = [0.0, 0.0, 0.0]"),
        "x.toml:3: [[object]] `a`: a cylinder needs size = [diameter, height] of positive numbers, found [0.1, -0.1]",
    );
    fails(
        &obj("name = \"a\"\nshape = \"box\"\nsize = [0.1, 0.1, 0.1]\nat = [0.0, 0.0, 0.0]\ncolor = [1, 2, 3]\ntexture = \"magic_paper\""),
        "x.toml:3: [[object]] `a`: give either color or texture, not both",
    );
    fails(
        &obj("name = \"a\"\nshape = \"box\"\nsize = [0.1, 0.1, 0.1]\nat = [0.0, 0.0, 0.0]\ntexture = \"wood\""),
        "x.toml:3: [[object]] `a`: unknown texture `wood` (expected one of: magic_paper)",
    );
    fails(
        &obj("name = \"a\"\nshape = \"box\"\nsize = [0.1, 0.1, 0.1]\nat = [5.0, 0.0, 0.0]"),
        "x.toml:3: [[object]] `a`: nothing is under (5, 0): it is off the table and there is no floor",
    );
    fails(
        &format!("{TABLE}\n[[object]]\nname = \"a\"\nshape = \"box\"\nsize = [0.1, 0.1, 0.1]\nat = [0.0, 0.0, 0.0]\n\n[[object]]\nname = \"a\"\nshape = \"box\"\nsize = [0.1, 0.1, 0.1]\nat = [0.5, 0.0, 0.0]\n"),
        "x.toml:9: [[object]] `a`: the name is used twice",
    );
    fails(
        "table = { surface_z = 0.0, extent = [[1.0, -1.0], [-1.0, 1.0]] }\n",
        "x.toml:1: [table] extent must be [[x_lo, x_hi], [y_lo, y_hi]] with lo < hi, found [[1.0, -1.0], [-1.0, 1.0]]",
    );
    fails(&format!("{TABLE}floor = {{ z = 0.5 }}\n"), "x.toml:2: [floor] z = 0.5 must be below the table top (0)");
    fails(
        "floor = { z = 0.0 }\n[[wall]]\nfrom = [1.0, 1.0]\nto = [1.0, 1.0]\nheight = 0.5\n",
        "x.toml:2: [[wall]] needs finite from and to that differ and a positive height, found from [1.0, 1.0], to [1.0, 1.0], height 0.5",
    );
    fails("floor = { z = 0.0, color = [300, 0, 0] }\n", "x.toml:1: invalid value: integer `300`, expected u8");
    fails(
        "floor = { z = 0.0 }\nwater = { extent = [[0.0, 0.1], [0.0, 0.1]], depth = 0.03 }\n",
        "x.toml:2: [water] stands on the table: the scene needs a [table]",
    );
    fails(
        &format!("{TABLE}water = {{ extent = [[0.1, 0.0], [0.0, 0.1]], depth = 0.03 }}\n"),
        "x.toml:2: [water] extent must be [[x_lo, x_hi], [y_lo, y_hi]] with lo < hi, found [[0.1, 0.0], [0.0, 0.1]]",
    );
    fails(
        &format!("{TABLE}water = {{ extent = [[0.0, 0.1], [0.0, 0.1]], depth = 0.0 }}\n"),
        "x.toml:2: [water] depth must be in (0, 0.5] m, found 0",
    );
    fails(
        &format!("{TABLE}water = {{ extent = [[0.0, 0.1], [0.0, 0.1]], depth = 0.03, ripple = 2.0 }}\n"),
        "x.toml:2: [water] ripple (the largest slope) must be in [0, 1], found 2",
    );
    fails(
        &format!("{TABLE}light = {{ over = [nan, 0.0] }}\n"),
        "x.toml:2: [light] over = [x, y] must be finite numbers, found [NaN, 0.0]",
    );
}

#[test]
fn a_light_and_water_are_read_into_the_scene_and_what_the_renderer_draws() {
    let text = format!(
        "{TABLE}light = {{ over = [0.6, 0.3] }}\nwater = {{ extent = [[0.5, 0.7], [0.2, 0.4]], depth = 0.04 }}\n"
    );
    let scene = parse_scene("x.toml", &text).expect("a scene with light and water");
    assert_eq!(scene.light.as_ref().map(|l| l.over), Some([0.6, 0.3]));
    let water = scene.water.as_ref().expect("water");
    assert_eq!(
        (water.extent, water.depth, water.ripple),
        ([[0.5, 0.7], [0.2, 0.4]], 0.04, 0.15),
        "ripple defaults to 0.15"
    );
    let world = back_robots::sim::SimWorld::new(scene, back_robots::sim::SimClock::new());
    let drawn = world.render_scene();
    assert_eq!(drawn.light, Some([0.6, 0.3]));
    assert_eq!(drawn.water.map(|w| (w.extent, w.depth, w.ripple)), Some(([[0.5, 0.7], [0.2, 0.4]], 0.04, 0.15)));
    assert!(shipped("tabletop").light.is_none() && shipped("tabletop").water.is_none());
}

#[test]
fn a_scene_file_on_disk_loads_and_a_missing_one_is_named() {
    let dir = std::env::temp_dir().join(format!("back-scenes-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch dir");
    let path = dir.join("mine.toml");
    std::fs::write(&path, "seed = 7\nfloor = { z = 0.0 }\n").expect("write");
    let s = load_scene(&path).expect("loads");
    assert_eq!((s.seed, s.floor.map(|f| f.z)), (7, Some(0.0)));
    let e = load_scene(&dir.join("missing.toml")).expect_err("missing");
    assert!(e.to_string().contains("missing.toml: cannot read the file"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}
