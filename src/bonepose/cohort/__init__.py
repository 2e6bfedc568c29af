"""A lab's cohort: sample sheets of subjects and trials (:mod:`.sheets`), for the cohort workflow."""
