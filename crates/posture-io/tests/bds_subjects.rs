//! The shared BDS recordings grouped by subject (`load_bds_subjects`): the two subjects of the
//! subset with their three eyes-open, firm-surface trials, and the errors on a damaged table.

mod common;

use std::path::{Path, PathBuf};

use posture_io::forceplate::{load_bds_subjects, read_bds, ForcePlateError, BDS_INFO_FILE};

#[test]
fn eyes_open_firm_gives_subjects_1_and_12_with_three_trials_each() {
    let Some(dir) = common::bds_dir_or_skip() else {
        return;
    };
    let subjects = load_bds_subjects(&dir, "Open", "Firm").unwrap();
    assert_eq!(subjects.len(), 2);
    let (s1, s12) = (&subjects[0], &subjects[1]);
    assert_eq!(s1.label, "BDS subject 1 (F, 33 y, 157.5 cm, 54.2 kg)");
    assert_eq!(s12.label, "BDS subject 12 (M, 25 y, 181.5 cm, 67.8 kg)");
    assert_eq!(s1.height_m, Some(1.575));
    assert_eq!(s12.height_m, Some(1.815));
    assert_eq!(s1.mass_kg, Some(54.2));
    assert_eq!(s12.mass_kg, Some(67.8));
    let names = |s: &posture_study::reproduce::RecordedSubject| -> Vec<String> {
        s.trials
            .iter()
            .map(|t| {
                Path::new(&t.name)
                    .file_name()
                    .unwrap()
                    .to_string_lossy()
                    .into_owned()
            })
            .collect()
    };
    assert_eq!(names(s1), ["BDS00001.txt", "BDS00002.txt", "BDS00003.txt"]);
    assert_eq!(names(s12), ["BDS00139.txt", "BDS00140.txt", "BDS00141.txt"]);
    // Each trial is what the BDS reader reads (the AP axis decided there), 60 s at 100 Hz.
    let direct = read_bds(&dir.join("BDS00140.txt")).unwrap();
    assert_eq!(s12.trials[1].ap_m, direct.ap_m);
    for t in s1.trials.iter().chain(&s12.trials) {
        assert_eq!(t.ap_m.len(), 6000, "{}", t.name);
        assert!((t.rate_hz - 100.0).abs() < 1e-9, "{}", t.name);
    }
}

#[test]
fn other_conditions_and_case_insensitive_names() {
    let Some(dir) = common::bds_dir_or_skip() else {
        return;
    };
    let subjects = load_bds_subjects(&dir, "closed", "FOAM").unwrap();
    assert_eq!(subjects.len(), 2);
    assert!(subjects[0].trials[0].name.ends_with("BDS00010.txt"));
    // Subject 12's closed-foam trials come first in the table; subjects keep the table's order.
    assert!(subjects.iter().all(|s| s.trials.len() == 3));
}

#[test]
fn bad_condition_names_are_rejected_with_the_valid_values() {
    let e = load_bds_subjects(Path::new("/nonexistent"), "Half", "Firm").unwrap_err();
    assert!(matches!(e, ForcePlateError::InvalidOption { .. }), "{e}");
    assert_eq!(e.to_string(), "invalid vision = Half: one of Open, Closed");
    let e = load_bds_subjects(Path::new("/nonexistent"), "Open", "Ice").unwrap_err();
    assert_eq!(e.to_string(), "invalid surface = Ice: one of Firm, Foam");
}

/// A temporary directory holding a subject table `table` and, for every trial it names,
/// a copy of a real BDS trial.
fn fixture(name: &str, table: &str) -> Option<PathBuf> {
    let src = common::bds_dir()?;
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
    Some(dir)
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
        let Some(dir) = fixture(name, &table) else {
            println!("NOTICE: shared/data/bds not found (set POSTURE_BDS_DIR); test skipped");
            return;
        };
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
    let Some(dir) = fixture("missing-trial", &table) else {
        println!("NOTICE: shared/data/bds not found (set POSTURE_BDS_DIR); test skipped");
        return;
    };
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
