#!/usr/bin/env bash
# Makes sure a Vulkan driver is present. On a machine with a GPU driver (or lavapipe already
# installed) it installs nothing; otherwise it installs Mesa lavapipe (Debian/Ubuntu:
# mesa-vulkan-drivers), saying so.
set -euo pipefail

have_loader() { ldconfig -p 2>/dev/null | grep -q 'libvulkan\.so\.1'; }
have_icd() {
    local d
    for d in /usr/share/vulkan/icd.d /etc/vulkan/icd.d /usr/local/share/vulkan/icd.d; do
        compgen -G "$d/*.json" >/dev/null && return 0
    done
    [ -n "${VK_ICD_FILENAMES:-}${VK_DRIVER_FILES:-}" ]
}

if have_loader && have_icd; then
    exit 0
fi

echo "ensure-vulkan: no Vulkan driver found; installing Mesa lavapipe (mesa-vulkan-drivers)" >&2
if ! command -v apt-get >/dev/null 2>&1; then
    echo "ensure-vulkan: apt-get not found: install your distribution's Mesa Vulkan drivers (lavapipe) by hand" >&2
    exit 1
fi
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
    if command -v sudo >/dev/null 2>&1; then
        SUDO="sudo"
    else
        echo "ensure-vulkan: not root and no sudo: run 'apt-get install mesa-vulkan-drivers' as root" >&2
        exit 1
    fi
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends mesa-vulkan-drivers libvulkan1 >/dev/null
echo "ensure-vulkan: installed mesa-vulkan-drivers" >&2
