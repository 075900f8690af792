"""The in-window "Open files" browser (when no native file dialog exists): a plain ImGui window.

Click a file to pick it (Ctrl+click to pick several), double-click a folder
to enter it or a file to open it, type a path and press Enter, or choose a
recent folder. The picked files are handed to the window through
``Requests.open_paths`` (``Requests.retarget_paths`` for the skeleton of
"Retarget onto...").
"""

from __future__ import annotations

from imgui_bundle import imgui

from ..model.file_browser import FILTERS, PURPOSES, FileBrowser
from ..model.state import ViewerState
from .panels import ERROR_COLOR, button_width
from .requests import Requests

SIZE_SHARE = 0.8  # of the window, at most
MAX_SIZE = (720.0, 560.0)


def draw_browser(state: ViewerState, requests: Requests) -> None:
    """Draw the browser while ``state.browser`` is set; close it on Open or Cancel."""
    browser = state.browser
    if browser is None:
        return
    display = imgui.get_io().display_size
    width = min(display.x * SIZE_SHARE, MAX_SIZE[0])
    height = min(display.y * SIZE_SHARE, MAX_SIZE[1])
    imgui.set_next_window_pos(
        imgui.ImVec2(display.x / 2, display.y / 2), imgui.Cond_.always, imgui.ImVec2(0.5, 0.5)
    )
    imgui.set_next_window_size(imgui.ImVec2(width, height), imgui.Cond_.always)
    flags = imgui.WindowFlags_.no_collapse | imgui.WindowFlags_.no_saved_settings
    expanded, still_open = imgui.begin(PURPOSES[browser.purpose], True, flags)
    if expanded:
        chosen = browser_contents(browser, requests)
        if chosen and browser.purpose == "retarget":
            requests.retarget_paths = chosen[:1]
        elif chosen:
            requests.open_paths = chosen
        still_open = still_open and not chosen
        if requests.widget("browser_cancel", imgui.button("Cancel")):
            still_open = False
    imgui.end()
    if not still_open:
        state.browser = None


def browser_contents(browser: FileBrowser, requests: Requests) -> list:
    """The rows of the browser; returns the files to open now (usually none)."""
    style = imgui.get_style()
    if requests.widget("browser_up", imgui.button("Up")):
        browser.up()
    imgui.same_line()
    imgui.set_next_item_width(-button_width("Go") - style.item_spacing.x)
    entered, browser.path_text = imgui.input_text(
        "##path", browser.path_text, imgui.InputTextFlags_.enter_returns_true
    )
    requests.widget("browser_path")
    imgui.same_line()
    go = requests.widget("browser_go", imgui.button("Go"))
    chosen = browser.submit_path() if entered or go else []
    half = (imgui.get_content_region_avail().x - style.item_spacing.x) / 2
    imgui.set_next_item_width(half)
    recent = [str(folder) for folder in browser.recent]
    changed, index = imgui.combo("##recent", 0, recent)
    if requests.widget("browser_recent", changed) and index > 0:
        browser.go(browser.recent[index])
    imgui.same_line()
    imgui.set_next_item_width(half)
    labels = list(FILTERS)
    changed, index = imgui.combo("##filter", labels.index(browser.filter), labels)
    if requests.widget("browser_filter", changed):
        browser.filter = labels[index]
    folders, files = browser.entries()
    footer = imgui.get_frame_height_with_spacing() * 2 + imgui.get_text_line_height_with_spacing()
    if imgui.begin_list_box("##entries", imgui.ImVec2(-1, -footer)):
        for name in folders:
            if imgui.selectable(f"[folder] {name}/", False)[0]:
                requests.widget(f"browser_entry:{name}")
                entered_folder = name
                browser.go(browser.folder / entered_folder)
                break
            requests.widget(f"browser_entry:{name}")
        else:
            for name in files:
                clicked = imgui.selectable(
                    name, name in browser.selected, imgui.SelectableFlags_.allow_double_click
                )[0]
                requests.widget(f"browser_entry:{name}")
                if clicked:
                    browser.pick(name, add=imgui.get_io().key_ctrl)
                    if imgui.is_mouse_double_clicked(imgui.MouseButton_.left):
                        chosen = browser.chosen()
        imgui.end_list_box()
    if browser.error:
        imgui.text_colored(ERROR_COLOR, browser.error)
    else:
        count = len(browser.selected)
        imgui.text(f"{count} file{'s' if count != 1 else ''} picked" if count else "Pick files")
    imgui.begin_disabled(not browser.selected)
    if requests.widget("browser_open", imgui.button("Open")):
        chosen = browser.chosen()
    imgui.end_disabled()
    imgui.same_line()
    return chosen
