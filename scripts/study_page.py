"""What the study scripts of docs/open-questions.md share: writing their tables into the page."""

PAGE = "docs/open-questions.md"


def write_between(tag, lines, page=PAGE):
    """Replaces the text between <!-- tag:begin --> and <!-- tag:end --> of `page` with `lines`,
    and prints them."""
    text = open(page).read()
    begin, end = f"<!-- {tag}:begin -->", f"<!-- {tag}:end -->"
    a, b = text.index(begin) + len(begin), text.index(end)
    open(page, "w").write(text[:a] + "\n" + "\n".join(lines) + "\n" + text[b:])
    print("\n".join(lines))
