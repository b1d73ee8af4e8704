(function(){
  var names=['render','reference','error heatmap'], shown=0;
  function show(img,i){
    var s=img.getAttribute('data-srcs').split('|'); i=i%s.length;
    img.setAttribute('data-i',i); img.src=s[i];
    var c=document.getElementById(img.id+'-cap'); if(c){c.textContent=names[i];}
  }
  document.addEventListener('click',function(e){
    var t=e.target;
    if(t.classList&&t.classList.contains('flip')){
      show(t,parseInt(t.getAttribute('data-i')||'0')+1);}});
  document.addEventListener('keydown',function(e){
    if(e.key==='f'||e.key==='F'||e.key===' '){
      shown=(shown+1)%names.length;
      var all=document.querySelectorAll('img.flip');
      for(var k=0;k<all.length;k++){show(all[k],shown);} e.preventDefault();}});
  window.addEventListener('load',function(){
    var imgs=document.images, ok=0;
    for(var k=0;k<imgs.length;k++){if(imgs[k].complete&&imgs[k].naturalWidth>0){ok++;}}
    var rows=[], t=document.querySelectorAll('table.methods');
    for(var k=0;k<t.length;k++){rows.push(t[k].querySelectorAll('tbody tr').length);}
    document.body.setAttribute('data-images-loaded',ok);
    document.body.setAttribute('data-images',imgs.length);
    document.body.setAttribute('data-table-rows',JSON.stringify(rows));
    document.body.setAttribute('data-width',document.documentElement.scrollWidth);
  });
})();
