<?xml version="1.0" encoding="UTF-8"?>
<!-- PETS-style CVML ground truth -->
<dataset name="sample">
  <frame number="0">
    <objectlist>
      <object id="0">
        <orientation>90</orientation>
        <box h="100" w="40" xc="120" yc="100"/>
        <appearance>appear</appearance>
      </object>
      <object id="1">
        <box xc='320.5' yc='110' w='38' h='96' />
      </object>
    </objectlist>
  </frame>
  <frame number="1">
    <objectlist/>
  </frame>
  <frame number="2">
    <objectlist>
      <object id="0">
        <box h="100" w="40" xc="126" yc="100"/>
      </object>
    </objectlist>
  </frame>
</dataset>
