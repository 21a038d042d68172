"""REPORT.md includes the studies' own summaries, headings shifted and links pointed into their folders."""

from __future__ import annotations

from experiments.studies.reproduction_report import FURTHER_STUDIES, further_studies


def test_no_study_output_no_section(tmp_path):
    assert further_studies(tmp_path) == ""


def test_study_summary_included_with_shifted_headings_and_links(tmp_path):
    folder, command = FURTHER_STUDIES[1]
    (tmp_path / folder).mkdir()
    (tmp_path / folder / "summary.md").write_text("# Title\n\n## Part\n\n![fig](a.png) [web](https://x.org/b)\n")
    text = further_studies(tmp_path)
    lines = text.splitlines()
    assert "# Further studies" in lines and "## Title" in lines and "### Part" in lines
    assert "![fig](" + folder + "/a.png)" in text and "(https://x.org/b)" in text
    assert f"hinf-lmi {command}" in text
