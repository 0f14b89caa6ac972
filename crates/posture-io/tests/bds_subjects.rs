//! The bundled BDS recordings grouped by subject (`load_bds_subjects`): the ten subjects of
//! `data/bds` with their three trials in each condition, and the errors on a damaged table.

mod common;

use std::path::{Path, PathBuf};

use posture_io::forceplate::{
    load_bds_subjects, read_bds, ForcePlateError, BDS_INFO_FILE, BDS_SURFACES, BDS_VISIONS,
};
use posture_study::reproduce::RecordedSubject;

/// The subjects of the bundled subset in the table's order: label (age in completed years),
/// and their eyes-open, firm-surface trials.
const OPEN_FIRM: [(&str, [&str; 3]); 10] = [
    (
        "BDS subject 1 (F, 33 y, 157.5 cm, 54.2 kg)",
        ["BDS00001", "BDS00002", "BDS00003"],
    ),
    (
        "BDS subject 2 (F, 27 y, 154 cm, 44 kg)",
        ["BDS00013", "BDS00014", "BDS00015"],
    ),
    (
        "BDS subject 3 (M, 36 y, 161.7 cm, 63.4 kg)",
        ["BDS00028", "BDS00029", "BDS00030"],
    ),
    (
        "BDS subject 5 (F, 18 y, 162 cm, 56.45 kg)",
        ["BDS00055", "BDS00056", "BDS00057"],
    ),
    (
        "BDS subject 6 (M, 49 y, 163.5 cm, 70.65 kg)",
        ["BDS00067", "BDS00068", "BDS00072"],
    ),
    (
        "BDS subject 8 (F, 22 y, 161.8 cm, 65.4 kg)",
        ["BDS00088", "BDS00089", "BDS00090"],
    ),
    (
        "BDS subject 9 (F, 23 y, 158 cm, 66 kg)",
        ["BDS00097", "BDS00098", "BDS00099"],
    ),
    (
        "BDS subject 10 (F, 26 y, 162.7 cm, 49.1 kg)",
        ["BDS00115", "BDS00116", "BDS00117"],
    ),
    (
        "BDS subject 11 (M, 41 y, 166.8 cm, 70.1 kg)",
        ["BDS00127", "BDS00128", "BDS00129"],
    ),
    (
        "BDS subject 12 (M, 25 y, 181.5 cm, 67.8 kg)",
        ["BDS00139", "BDS00140", "BDS00141"],
    ),
];

/// The file stems of a subject's trials.
fn stems(s: &RecordedSubject) -> Vec<String> {
    s.trials
        .iter()
        .map(|t| {
            Path::new(&t.name)
                .file_stem()
                .unwrap()
                .to_string_lossy()
                .into_owned()
        })
        .collect()
}

#[test]
fn eyes_open_firm_gives_the_ten_subjects_with_three_trials_each() {
    let dir = common::bds_dir();
    let subjects = load_bds_subjects(&dir, "Open", "Firm").unwrap();
    let got: Vec<(&str, Vec<String>)> = subjects
        .iter()
        .map(|s| (s.label.as_str(), stems(s)))
        .collect();
    let want: Vec<(&str, Vec<String>)> = OPEN_FIRM
        .iter()
        .map(|(l, t)| (*l, t.iter().map(|x| x.to_string()).collect()))
        .collect();
    assert_eq!(got, want);
    let (s1, s12) = (&subjects[0], &subjects[9]);
    assert_eq!(s1.height_m, Some(1.575));
    assert_eq!(s12.height_m, Some(1.815));
    assert_eq!(s1.mass_kg, Some(54.2));
    assert_eq!(s12.mass_kg, Some(67.8));
    // Subject 6's height and mass (70.65 kg, 163.5 cm), the table's values divided by 100 for m.
    assert_eq!(subjects[4].height_m, Some(1.635));
    assert_eq!(subjects[4].mass_kg, Some(70.65));
    // Each trial is what the BDS reader reads (the AP axis decided there), 60 s at 100 Hz.
    let direct = read_bds(&dir.join("BDS00140.txt")).unwrap();
    assert_eq!(s12.trials[1].ap_m, direct.ap_m);
    for t in subjects.iter().flat_map(|s| &s.trials) {
        assert_eq!(t.ap_m.len(), 6000, "{}", t.name);
        assert!((t.rate_hz - 100.0).abs() < 1e-9, "{}", t.name);
    }
}

#[test]
fn every_condition_gives_the_ten_subjects_and_together_every_trial_once() {
    let dir = common::bds_dir();
    let mut all: Vec<String> = Vec::new();
    for vision in BDS_VISIONS {
        for surface in BDS_SURFACES {
            let subjects = load_bds_subjects(&dir, vision, surface).unwrap();
            let labels: Vec<&str> = subjects.iter().map(|s| s.label.as_str()).collect();
            let want: Vec<&str> = OPEN_FIRM.iter().map(|(l, _)| *l).collect();
            assert_eq!(labels, want, "{vision} {surface}");
            for s in &subjects {
                assert_eq!(s.trials.len(), 3, "{vision} {surface}: {}", s.label);
                all.extend(stems(s));
            }
        }
    }
    assert_eq!(all.len(), 120);
    all.sort();
    all.dedup();
    assert_eq!(all.len(), 120, "a trial in two conditions");
}

#[test]
fn other_conditions_and_case_insensitive_names() {
    let dir = common::bds_dir();
    let subjects = load_bds_subjects(&dir, "closed", "FOAM").unwrap();
    assert_eq!(subjects.len(), 10);
    assert_eq!(stems(&subjects[0]), ["BDS00010", "BDS00011", "BDS00012"]);
    assert_eq!(stems(&subjects[9]), ["BDS00133", "BDS00134", "BDS00135"]);
    assert!(subjects.iter().all(|s| s.trials.len() == 3));
}

#[test]
fn bad_condition_names_are_rejected_with_the_valid_values() {
    let e = load_bds_subjects(Path::new("/nonexistent"), "Half", "Firm").unwrap_err();
    assert!(matches!(e, ForcePlateError::InvalidOption(_)), "{e}");
    assert_eq!(e.to_string(), "invalid vision = Half: one of Open, Closed");
    let e = load_bds_subjects(Path::new("/nonexistent"), "Open", "Ice").unwrap_err();
    assert_eq!(e.to_string(), "invalid surface = Ice: one of Firm, Foam");
}

/// A temporary directory holding a subject table `table` and, for every trial it names,
/// a copy of a real BDS trial.
fn fixture(name: &str, table: &str) -> PathBuf {
    let src = common::bds_dir();
    let dir = std::env::temp_dir().join(format!(
        "posture-bds-subjects-{name}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join(BDS_INFO_FILE), table).unwrap();
    for t in ["BDS00001", "BDS00002"] {
        std::fs::copy(src.join(format!("{t}.txt")), dir.join(format!("{t}.txt"))).unwrap();
    }
    dir
}

const HEAD: &str = "Trial\tSubject\tVision\tSurface\tAge\tAgeGroup\tGender\tHeight\tWeight\n";

#[test]
fn errors_name_the_file_line_and_field() {
    let cases: [(&str, String, &str); 6] = [
        (
            "missing-column",
            "Trial\tSubject\tVision\tSurface\tAge\tGender\tWeight\nBDS00001\t1\tOpen\tFirm\t33\tF\t54\n".into(),
            "line 1: no column \"Height\"",
        ),
        (
            "bad-height",
            format!("{HEAD}BDS00001\t1\tOpen\tFirm\t33\tYoung\tF\tabc\t54.2\n"),
            "line 2, field Height: \"abc\" is not a number > 0",
        ),
        (
            "path-in-trial",
            format!("{HEAD}../BDS00001\t1\tOpen\tFirm\t33\tYoung\tF\t157.5\t54.2\n"),
            "line 2, field Trial: \"../BDS00001\" is not a trial file name",
        ),
        (
            "disagreeing-rows",
            format!(
                "{HEAD}BDS00001\t1\tOpen\tFirm\t33\tYoung\tF\t157.5\t54.2\nBDS00002\t1\tOpen\tFirm\t33\tYoung\tF\t160\t54.2\n"
            ),
            "line 3, field Height: subject 1 has another Height on line 2",
        ),
        (
            "short-row",
            format!("{HEAD}BDS00001\t1\tOpen\tFirm\n"),
            "line 2, field (row): 4 fields where the header has 9",
        ),
        (
            "no-match",
            format!("{HEAD}BDS00001\t1\tClosed\tFirm\t33\tYoung\tF\t157.5\t54.2\n"),
            "no trial with Vision = Open and Surface = Firm",
        ),
    ];
    for (name, table, expected) in cases {
        let dir = fixture(name, &table);
        let e = load_bds_subjects(&dir, "Open", "Firm")
            .unwrap_err()
            .to_string();
        assert!(e.contains(BDS_INFO_FILE), "{name}: {e}");
        assert!(e.contains(expected), "{name}: {e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

#[test]
fn a_missing_trial_file_is_named() {
    let table = format!("{HEAD}BDS00001\t1\tOpen\tFirm\t33\tYoung\tF\t157.5\t54.2\nBDS09999\t1\tOpen\tFirm\t33\tYoung\tF\t157.5\t54.2\n");
    let dir = fixture("missing-trial", &table);
    let e = load_bds_subjects(&dir, "Open", "Firm").unwrap_err();
    assert!(matches!(e, ForcePlateError::Io { .. }), "{e}");
    assert!(e.to_string().contains("BDS09999.txt"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
    let e = load_bds_subjects(Path::new("/nonexistent-bds"), "Open", "Firm").unwrap_err();
    assert!(
        e.to_string()
            .contains("/nonexistent-bds/BDSinfoCOP-subset.tsv"),
        "{e}"
    );
}
