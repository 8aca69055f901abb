name: t
description: "café"
